"""The method description's scheme (after Mueller, Charypar & Gross 2003, 2D form).

Density (the particle itself included, pairs with ``r_ij < h``)::

    rho_i = 4 / (pi h^8) sum_j m_j (h^2 - r_ij^2)^3

Acceleration, with ``q_ij = r_ij / h``, ``p = k (rho - rho_0)`` per group::

    a_i = (1 / rho_i) sum_j f_ij + g
    f_ij = m_j / (pi h^4 rho_j) (1 - q_ij)
           [15 (p_i + p_j) (1 - q_ij) / q_ij x_ij - 40 mu_ij v_ij]

With one group ``p_i + p_j = k (rho_i + rho_j - 2 rho_0)`` and ``mu_ij = mu``: the method's
equation term by term. It is computed through the smoothing functions it is made of
(:mod:`taichi_sph.core.smoothing`)::

    f_ij = m_j / rho_j [ -(p_i + p_j) / 2 grad W_spiky(x_ij) + mu_ij lap W_visc(r_ij) v_ji ]

since ``grad W_spiky = -30 / (pi h^5) (h - r)^2 x_ij / r`` and
``lap W_visc = 40 / (pi h^5) (h - r)``; the pressure part is zero for coincident particles.
Each step: density, acceleration, symplectic Euler (:mod:`taichi_sph.core.integrate`), then
the walls (:mod:`taichi_sph.core.boundaries`).

Several groups (liquids of different reference densities), and solutions whose density follows
their concentration (:mod:`taichi_sph.core.solutes`), use the number-density form of
Solenthaler & Pajarola (2008, "Density contrast SPH interfaces"): ``rho_i = m_i delta_i`` with
``delta_i = 4 / (pi h^8) sum_j (h^2 - r_ij^2)^3``, so a light particle beside heavy ones is
not counted as compressed; the area ``m_j / rho_j`` in ``f_ij`` is then ``1 / delta_j``. Between
groups the viscosity is the harmonic mean ``mu_ij = 2 mu_i mu_j / (mu_i + mu_j)`` (the series
rule of Morris, Fox & Zhu 1997). With one group both reduce to the method's equations exactly
(a compile-time branch). ``mu`` is the liquid's viscosity plus its numerical viscosity
``alpha rho_0 c h / 8`` (Monaghan 2005, Rep. Prog. Phys. 68, 1703, sec. 4.4).

The method's ``(p_i + p_j)`` (Mueller's ``(p_i + p_j) / 2`` symmetrisation) is half of a
pressure gradient: on a regular lattice a linear pressure gives ``0.5 M grad p / rho`` with
``M`` the discrete moment of the spiky gradient (0.876 at ``h = 2.1`` spacings). The opt-in
``consistent`` pressure term (``[muller2003] pressure_term``) replaces it with
``2 (p_i rho_j / rho_i + p_j rho_i / rho_j)``, the usual ``p_i / rho_i^2 + p_j / rho_j^2``
form, which gives ``M grad p / rho``; with several groups it is
``2 (p_i delta_j / delta_i + p_j delta_i / delta_j)``, Solenthaler and Pajarola's form.

Walls (``simulation.wall_model``): ``reflect`` (the method's damped reflection only),
``mirror`` (the box walls also act through mirrored ghost particles: full support, free slip)
and ``mirror_no_slip`` (the images move against their originals).
"""

import taichi as ti

from ..neighbours import for_each_ghost, for_each_neighbour
from ..parameters import harmonic_mean, particle_mass
from ..smoothing import grad_w_spiky, lap_w_viscosity, w_poly6
from ..solutes import SoluteTerms
from ..stepping import finish_one
from ..timestep import MAX_MACH, explicit_limit
from ..validators import Strict, choice
from .base import Scheme

NUMERICAL_VISCOSITY_DIVISOR = 8.0
"""2D equivalence of Monaghan's artificial viscosity ``alpha`` and a kinematic viscosity:
``nu = alpha h c / 8`` (Monaghan 2005, Rep. Prog. Phys. 68, 1703, sec. 4.4)."""


class MullerOptions(Strict):
    """The ``[muller2003]`` table of a scene."""

    pressure_term: choice(
        "method",
        "consistent",
        doc="method: the description's p_i + p_j; "
        "consistent: 2 (p_i rho_j / rho_i + p_j rho_i / rho_j)",
    ) = "method"


@ti.data_oriented
class Muller2003(Scheme):
    """The method description's scheme (see the module text)."""

    name = "muller2003"
    static_flags = ("number_density", "consistent_pressure", "mirror_walls", "no_slip")
    default_h_per_dx = 2.1  # its support is h (the base's support_per_h)
    blow_up_hint = "bulk_modulus or viscosity"
    Options = MullerOptions
    wall_models = ("reflect", "mirror", "mirror_no_slip")

    def __init__(self, groups, wall_model=None, options=None):
        super().__init__(groups, wall_model, options)
        self.number_density = len(groups) > 1 or any(g.solutal_expansion > 0 for g in groups)
        self.consistent_pressure = self.options.pressure_term == "consistent"
        self.mirror_walls = self.wall_model.startswith("mirror")
        self.measures_floor_force = self.mirror_walls
        self.no_slip = self.wall_model == "mirror_no_slip"
        self.solute_terms = SoluteTerms(self)

    # -- host side ---------------------------------------------------------------------------

    @staticmethod
    def effective_viscosity(group, h: float) -> float:
        """``mu + alpha rho_0 c h / 8`` (kg/s): what the viscous term uses at this ``h``."""
        numerical = (
            group.numerical_viscosity
            * group.reference_density
            * group.bulk_sound_speed
            * h
            / NUMERICAL_VISCOSITY_DIVISOR
        )
        return group.viscosity + numerical

    def derived_columns(self, groups, h: float) -> dict[str, list[float]]:
        return {"mu": [self.effective_viscosity(g, h) for g in groups]}

    def derived_names(self) -> tuple[str, ...]:
        return ("mu",)

    def step_limit(self, groups, h, gravity):
        h = float(h)
        c = max(g.bulk_sound_speed for g in groups)
        nu = max(self.effective_viscosity(g, h) / g.reference_density for g in groups)
        return explicit_limit(h, c, nu, gravity, groups)

    def max_speed(self, groups) -> float:
        return MAX_MACH * max(g.bulk_sound_speed for g in groups)

    # -- pair terms ---------------------------------------------------------------------------

    @ti.func
    def support(self, params: ti.template()):
        return params.h[None]

    @ti.func
    def weight(self, r2, h):
        """Poly6, the density's smoothing function."""
        return w_poly6(r2, h)

    @ti.func
    def grad_w(self, x_ij, r, h):
        """The gradient the solute Laplacian uses: the spiky function's."""
        return grad_w_spiky(x_ij, r, h)

    @ti.func
    def density_term(
        self, state: ti.template(), params: ti.template(), i, j, x_ij, r2, flip, acc: ti.template()
    ):
        """``m_j W_poly6(r_ij)``: one pair's share of ``rho_i``; in the number-density form
        ``W_poly6(r_ij)``, a share of ``delta_i`` (a dissolving solid's weighted by ``phi``)."""
        if ti.static(self.number_density and params.solids):
            acc += state.phi[j] * w_poly6(r2, params.h[None])  # a dissolving solid fades out
        elif ti.static(self.number_density):
            acc += w_poly6(r2, params.h[None])
        else:
            acc += particle_mass(state, params, j) * w_poly6(r2, params.h[None])

    @ti.func
    def viscosity_between(self, params: ti.template(), state: ti.template(), i, j):
        """``mu_ij``: the group's ``mu``, or the harmonic mean of two groups' ``mu``."""
        mu_ij = params.mu[0]
        if ti.static(params.n_groups > 1):
            mu_ij = harmonic_mean(params.mu[state.group[i]], params.mu[state.group[j]])
        return mu_ij

    @ti.func
    def pressure_of(self, state: ti.template(), params: ti.template(), i):
        """``p_i = k (rho_i - rho_0)``; with solutes ``k (rho_i - rho_0 (1 + beta C_i))``."""
        g = state.group[i]
        p = ti.cast(0.0, float)
        if ti.static(params.solutes):
            rest = params.reference_density[g] * (1.0 + params.solutal_expansion[g] * state.conc[i])
            p = params.bulk_modulus[g] * (state.rho[i] - rest)
        else:
            p = params.bulk_modulus[g] * (state.rho[i] - params.reference_density[g])
        return p

    @ti.func
    def force_term(
        self, state: ti.template(), params: ti.template(), i, j, x_ij, r2, flip, acc: ti.template()
    ):
        """The method's ``f_ij`` (force per unit area): pressure plus viscosity; zero for
        ``j = i`` itself (but not for its mirror image, whose ``x_ij`` is not zero)."""
        if j != i or flip.min() < 0:
            h = params.h[None]
            r = ti.sqrt(r2)
            p_sum = state.p[i] + state.p[j]
            if ti.static(self.consistent_pressure):
                # 2 (p_i rho_j / rho_i + p_j rho_i / rho_j): with the 1 / (rho_i rho_j) below,
                # the gradient form 2 (p_i / rho_i^2 + p_j / rho_j^2) of Monaghan (1992)
                if ti.static(self.number_density):  # delta_j / delta_i = vol_i / vol_j
                    vol_i = state.vol[i]
                    vol_j = state.vol[j]
                    p_sum = 2.0 * (state.p[i] * vol_i / vol_j + state.p[j] * vol_j / vol_i)
                else:
                    rho_i = state.rho[i]
                    rho_j = state.rho[j]
                    p_sum = 2.0 * (state.p[i] * rho_j / rho_i + state.p[j] * rho_i / rho_j)
            mu_ij = self.viscosity_between(params, state, i, j)
            v_j = flip * state.v[j]  # a real neighbour, or an image with free slip
            if ti.static(self.no_slip):  # noqa: SIM102 (the outer condition is compile-time)
                if flip.min() < 0:
                    v_j = -state.v[j]  # no slip: the image moves against its original
            push = -0.5 * p_sum * grad_w_spiky(x_ij, r, h)
            drag = mu_ij * lap_w_viscosity(r, h) * (v_j - state.v[i])
            if ti.static(params.solids):
                acc += (state.phi[j] * state.vol[j]) * (push + drag)
            else:
                acc += state.vol[j] * (push + drag)

    # -- per particle --------------------------------------------------------------------------

    @ti.func
    def derive_pressure_and_area(self, state: ti.template(), params: ti.template(), i):
        """``p_i`` and ``vol_i = m_i / rho_i``: once per particle and step, not per pair."""
        state.p[i] = self.pressure_of(state, params, i)
        if ti.static(params.solids):  # a dissolved solid alone has no density and no area
            mass = particle_mass(state, params, i)
            state.vol[i] = mass / state.rho[i] if state.rho[i] > 0 else 0.0
        else:
            state.vol[i] = particle_mass(state, params, i) / state.rho[i]

    @ti.func
    def pressure_and_area(self, state: ti.template(), params: ti.template(), n):
        """:meth:`derive_pressure_and_area` for the ``n`` live particles."""
        for i in range(n):
            self.derive_pressure_and_area(state, params, i)

    @ti.func
    def density_phase(self, state: ti.template(), params: ti.template(), grid: ti.template(), n):
        """``rho_i`` for the ``n`` live particles (the hash must be current), with the
        pressure and area the acceleration derives from it; in the number-density form the
        pair sum is ``delta_i`` and ``rho_i = m_i delta_i``."""
        for i in range(n):
            rho = ti.cast(0.0, float)
            for_each_neighbour(grid, self, state, params, i, self.density_term, rho)
            if ti.static(self.number_density):
                rho *= particle_mass(state, params, i)
            state.rho[i] = rho
            self.derive_pressure_and_area(state, params, i)

    @ti.func
    def acceleration_one(self, state: ti.template(), params: ti.template(), grid: ti.template(), i):
        """``a_i = (1 / rho_i) sum_j f_ij + g`` (densities, pressures, areas current)."""
        f = ti.Vector.zero(float, 2)
        for_each_neighbour(grid, self, state, params, i, self.force_term, f)
        state.a[i] = f / state.rho[i] + params.gravity[None]

    @ti.func
    def acceleration_phase(
        self, state: ti.template(), params: ti.template(), grid: ti.template(), n
    ):
        """Every ``a_i``, after the pressures and areas (the densities may have been set
        other than by :meth:`density_phase`)."""
        self.pressure_and_area(state, params, n)
        for i in range(n):
            self.acceleration_one(state, params, grid, i)

    @ti.func
    def advance_sorted(
        self,
        state: ti.template(),
        params: ti.template(),
        grid: ti.template(),
        obstacles: ti.template(),
        n,
        dt,
        restitution,
    ):
        """The method's step on particles the hash has just sorted into the buffers:
        density (and, with solids, their flux scales, which need every density), then for
        each particle its acceleration, its solute rate and the rest of its step
        (:func:`~taichi_sph.core.stepping.finish_one`) in one loop: the finish writes only
        the state's own fields, which no neighbour sum reads."""
        self.density_phase(state.sorted, params, grid, n)
        if ti.static(params.solutes):
            for i in range(n):
                self.acceleration_one(state.sorted, params, grid, i)
            if ti.static(params.solids):
                self.solute_terms.flux_scales(grid, state.sorted, params, n, dt)
            for i in range(n):
                self.solute_terms.rate_one(grid, state.sorted, params, i)
                finish_one(state, params, grid, obstacles, i, dt, restitution)
        else:
            for i in range(n):
                self.acceleration_one(state.sorted, params, grid, i)
                finish_one(state, params, grid, obstacles, i, dt, restitution)

    @ti.func
    def floor_term(
        self, state: ti.template(), params: ti.template(), i, j, x_ij, r2, flip, acc: ti.template()
    ):
        """``f_ij`` from the images mirrored across the floor (below ``x_i``) alone."""
        if flip[1] < 0 and x_ij[1] > 0:
            self.force_term(state, params, i, j, x_ij, r2, flip, acc)

    @ti.func
    def floor_force(self, state: ti.template(), params: ti.template(), grid: ti.template(), n):
        """Force of the mirrored floor on the fluid, ``sum_i m_i / rho_i sum_ghosts f_ij``
        (N/m), into ``state.vector_sum``."""
        state.vector_sum[None] = ti.Vector.zero(float, 2)
        self.pressure_and_area(state, params, n)
        for i in range(n):
            f = ti.Vector.zero(float, 2)
            for_each_ghost(grid, self, state, params, i, self.floor_term, f)
            state.vector_sum[None] += params.mass[state.group[i]] / state.rho[i] * f
