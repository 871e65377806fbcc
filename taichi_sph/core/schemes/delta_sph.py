"""A weakly-compressible delta-SPH scheme with Adami walls and particle shifting.

With the Wendland C2 function ``W`` (support ``2h``, :mod:`taichi_sph.core.wendland`),
``x_ab = x_a - x_b``, ``v_ab = v_a - v_b``, ``V_b = m_b / rho_b``, for a fluid particle ``a``:

- continuity with density diffusion (Molteni & Colagrossi 2009; Antuono et al. 2010)::

      drho_a/dt = sum_b m_b v_ab . grad W_ab + delta h c0 sum_b V_b psi_ab . grad W_ab
      psi_ab = 2 [(rho_a - rho_b) - rho0 g . x_ab / c0^2] x_ab / |x_ab|^2

  between fluid particles of one liquid, ``psi`` subtracting the hydrostatic difference
  (Fourtakas et al. 2019; ``diffusion = "hydrostatic"``); or (``"renormalised"``, Antuono et
  al. 2010) ``psi_ab = [2 (rho_a - rho_b) - (<grad rho>_a^L + <grad rho>_b^L) . x_ab] x_ab /
  |x_ab|^2``, the renormalised density gradients of :mod:`.delta_gradients`; or
  (``"surface_renormalised"``, the default) the second where the free surface cuts the
  support of ``a`` or ``b`` (``div r`` below ``cut_support``), where the first pumps density
  into the top rows, and the first, which damps long pressure waves, elsewhere (README);
- momentum with the full pressure gradient, the liquid's viscosity (Morris, Fox & Zhu 1997)
  and an artificial viscosity (Monaghan; Marrone et al. 2011)::

      dv_a/dt = -sum_b m_b (p_a + p_b) / (rho_a rho_b) grad W_ab
                + sum_b m_b (mu_a + mu_b) / (rho_a rho_b) x_ab . grad W_ab / (r^2 + eta^2) v_ab
                + alpha h c0 (rho0 / rho_a) sum_b V_b pi_ab grad W_ab + g,
      pi_ab = v_ab . x_ab / (r^2 + eta^2);

- the equation of state ``p = c0^2 (rho - rho0)``, ``c0`` a liquid's ``sound_speed`` or
  ``sound_speed_factor sqrt(|g| H)`` with ``H`` its initial depth;
- walls of dummy particles (Adami, Hu & Adams 2012), ``ceil(2h / dx)`` rows, whose pressure is
  extrapolated from the fluid with gravity, ``p_w = sum_f (p_f + rho_f g . x_wf) W_wf / sum_f
  W_wf``, and density ``rho0 + p_w / c0^2``; for the viscous terms they move with the
  fluid's Shepard velocity ``v~ = sum v_f W / sum W`` mirrored in the wall: with ``no_slip``
  ``-v~``, with ``free_slip`` ``v~ - 2 (v~ . n) n`` (only its normal component reversed, so
  that the artificial viscosity damps the motion into the wall, :mod:`.delta_walls`; a
  dissolving solid's particles have no normal and stay out of them), and
  with ``wall_function`` the same, the fluid next to the tank's walls and the obstacles'
  faces taking a smooth wall's shear stress from the law of the wall
  (:mod:`taichi_sph.core.wall_function`); obstacles have rows of them behind every face, and
  no pair interacts through an obstacle (:mod:`taichi_sph.core.sight`);
- particle shifting, by the particle's own speed (Lind et al. 2012; Skillen et al. 2013) with
  the anti-clustering term of Sun et al. (2017, "delta-plus-SPH")::

      dr_a = -A h |v_a| dt sum_b [1 + R (W_ab / W(dx))^4] grad W_ab dx^2,  R = 0.2,

  (so a liquid at rest is not shifted), none for a particle at the free surface
  (``div r = -sum_b V_b x_ab . grad W_ab`` below ``free_surface``; 2 in the bulk), and only
  along the surface (without its component along ``n = -sum_b grad W_ab / |...|``) within the
  support of a free-surface particle or below ``near_surface``; at most a quarter spacing,
  never through an obstacle; in the density as ``rho += dr . grad rho`` (``shift_density =
  "taylor"``: blind to its divergence, ``m / rho`` lags the spacing after violent flows) or
  in the continuity's pair velocity ``v_ab + (dr_a - dr_b) / dt`` (``"continuity"``);
- leapfrog time stepping (kick-drift with velocity and density at half steps, positions at
  whole steps), ``dt <= 0.25 h / c0`` and the viscous and body-force limits.
"""

import math

import numpy as np
import taichi as ti

from ..fields import INT, REAL, VECTOR, WALL, FieldSpec, carry_slot, is_fluid
from ..hashing import count_one
from ..neighbours import for_each_neighbour
from ..parameters import particle_mass
from ..solutes import SoluteTerms
from ..stepping import settle_one
from ..timestep import MAX_MACH, explicit_limit
from ..wall_function import ALL_WALLS, FLOOR
from . import delta_setup
from .base import Scheme
from .delta_setup import DeltaOptions
from .delta_terms import DeltaPairTerms
from .delta_walls import DeltaWalls


@ti.data_oriented
class DeltaSPH(DeltaPairTerms, DeltaWalls, Scheme):
    """The delta-SPH scheme (see the module text)."""

    name = "delta_sph"
    static_flags = ("no_slip", "shifting", "several_liquids", "subtract_hydrostatic")
    static_flags += ("obstacle_walls", "renormalised", "taylor_shift", "moving_shift", "cut")
    static_flags += ("friction",)
    support_per_h = 2.0
    cells_per_support = 2
    default_h_per_dx = 1.5
    Options = DeltaOptions
    wall_models = ("free_slip", "no_slip", "wall_function")
    carries_solutes = True
    fits_masses = False
    needs_spacing = True
    stores_elastic_energy = True
    blow_up_hint = "the liquids' sound_speed or delta_sph.sound_speed_factor"
    fields = (
        FieldSpec("rho", REAL, "density (kg/m^2), evolved", "carry", "in"),
        FieldSpec("p", REAL, "pressure (Pa m)", "carry", "out"),
        FieldSpec("kind", INT, "0: fluid, 1: wall", "carry", "in"),
        FieldSpec("shift", VECTOR, "the last step's shift (m)", None, "out"),
        FieldSpec("div", REAL, "div r: 2 in the bulk, less near the free surface", "carry", "in"),
        FieldSpec("vol", REAL, "V = m / rho (m^2); a wall particle's lattice area", "carry", "in"),
        FieldSpec("face", VECTOR, "an obstacle's wall particle's way to its face", "carry", "in"),
        FieldSpec("near", INT, "1 within a support of an obstacle, in this step's order"),
        FieldSpec("grad_rho", VECTOR, "renormalised density gradient (kg/m^3)"),
    )
    constant_names = ("delta", "alpha", "shift_coefficient", "inv_w_dx", "wall_volume")
    constant_names += ("fs", "near", "cut_div", "half_dt", "background_density", "lid")

    def __init__(self, groups, wall_model=None, options=None):
        super().__init__(groups, wall_model, options)
        self.no_slip = self.wall_model == "no_slip"
        self.friction = self.wall_model == "wall_function"  # free slip and the wall's stress
        self.measures_floor_force = True
        self.shifting = bool(self.options.shifting)
        self.several_liquids = len(groups) > 1
        self.subtract_hydrostatic = bool(self.options.subtract_hydrostatic)
        self.renormalised = self.options.diffusion in ("renormalised", "surface_renormalised")
        self.cut = self.options.diffusion == "surface_renormalised"  # only in cut supports
        moving = self.options.shift_density == "continuity"  # dr in the continuity's motion
        self.moving_shift = self.shifting and moving
        self.taylor_shift = self.shifting and not moving  # rho += dr . grad rho
        self.force_width = 13 if self.renormalised else 10  # force_term's sums
        self.obstacle_walls = False  # whether obstacles have wall particles: set by prepare()
        self.solute_terms = SoluteTerms(self)
        self.sound_speeds: np.ndarray | None = None  # per group, set by prepare()

    # -- host side ---------------------------------------------------------------------------

    def prepare(self, spec, x, group) -> None:
        """Each liquid's sound speed from its initial depth (where it sets none), and whether
        the pairs must look past obstacles (:mod:`taichi_sph.core.sight`)."""
        self.obstacle_walls = bool(spec.obstacles)
        factor = self.options.sound_speed_factor
        self.sound_speeds = delta_setup.sound_speeds(spec, x, group, factor)

    def wall_particles(self, spec) -> np.ndarray:
        return delta_setup.all_walls(spec, self.support_per_h * spec.h)[0]

    def initial_columns(self, spec, x, group, n, solute=None) -> dict[str, np.ndarray]:
        faces = delta_setup.all_walls(spec, self.support_per_h * spec.h)[1]
        speeds, masses = self.sound_speeds, self.default_masses(spec)
        return delta_setup.initial_columns(spec, x, group, n, solute, speeds, masses, faces)

    def default_masses(self, spec) -> np.ndarray:
        return np.array([g.reference_density * spec.spacing**2 for g in spec.groups])

    def derived_columns(self, groups, h):
        return {"c0": list(self._speeds(groups))}

    def derived_names(self):
        return ("c0",)

    def constants(self, spec) -> dict[str, float]:
        return delta_setup.constants(self.options, spec)

    def _speeds(self, groups) -> np.ndarray:
        if self.sound_speeds is not None:
            return self.sound_speeds
        return np.array([g.sound_speed or math.nan for g in groups])

    def step_limit(self, groups, h, gravity):
        c = float(np.nanmax(self._speeds(groups)))
        nu = max(g.viscosity / g.reference_density for g in groups)
        return explicit_limit(float(h), c, nu, gravity, groups)

    def max_speed(self, groups) -> float:
        return MAX_MACH * float(np.nanmax(self._speeds(groups)))

    def elastic_energy(self, groups, rho, masses, group, conc) -> float:
        """:func:`.delta_setup.elastic_energy` with the liquids' sound speeds."""
        return delta_setup.elastic_energy(groups, self._speeds(groups), rho, masses, group, conc)

    # -- per particle --------------------------------------------------------------------------

    @ti.func
    def pressure_of(self, state: ti.template(), params: ti.template(), i):
        """``p = c0^2 (rho - rho0)`` of fluid particle ``i`` (``rho0 (1 + beta C)``)."""
        c0 = params.c0[state.group[i]]
        return c0 * c0 * (state.rho[i] - self.reference_of(state, params, i))

    @ti.func
    def set_pressure(self, state: ti.template(), params: ti.template(), i):
        """Fluid particle ``i``'s pressure and volume ``V = m / rho`` from its density."""
        state.p[i] = self.pressure_of(state, params, i)
        state.vol[i] = particle_mass(state, params, i) / state.rho[i]

    @ti.func
    def density_phase(self, state: ti.template(), params: ti.template(), grid: ti.template(), n):
        """Fluid pressures (and volumes) from the densities, then the walls' state."""
        self.mark_near(state, params, n)
        for i in range(n):
            if is_fluid(state, i):
                self.set_pressure(state, params, i)
        for i in range(n):
            if not is_fluid(state, i):
                self.wall_state(state, params, grid, i)

    @ti.func
    def acceleration_phase(
        self, state: ti.template(), params: ti.template(), grid: ti.template(), n
    ):
        """Every fluid particle's acceleration (the densities and wall states current)."""
        self.mark_near(state, params, n)
        for i in range(n):
            if is_fluid(state, i):
                acc = ti.Vector.zero(float, self.force_width)
                self.pairs(grid, state, params, i, self.force_term, acc)
                rho_a = ti.Vector([acc[0], acc[1]])
                state.a[i] = rho_a / state.rho[i] + self.body_force(params, state.rho[i])
                state.a[i] += self.wall_shear(state, params, i, ALL_WALLS)
                if ti.static(self.renormalised):
                    state.grad_rho[i] = self.renormalised_gradient(acc)

    @ti.func
    def floor_force(self, state: ti.template(), params: ti.template(), grid: ti.template(), n):
        """Force of the floor's wall particles on the fluid, ``sum_a m_a a_a(floor)`` (N/m,
        ``m_a / rho_a = V_a`` times :meth:`force_term`'s sum), into ``state.vector_sum``."""
        state.vector_sum[None] = ti.Vector.zero(float, 2)
        self.mark_near(state, params, n)
        for i in range(n):
            if is_fluid(state, i):
                acc = ti.Vector.zero(float, self.force_width)
                for_each_neighbour(grid, self, state, params, i, self.floor_term, acc)
                state.vector_sum[None] += state.vol[i] * ti.Vector([acc[0], acc[1]])
                shear = self.wall_shear(state, params, i, (FLOOR,))
                state.vector_sum[None] += state.vol[i] * state.rho[i] * shear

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
        """A step on particles the hash has just sorted into the buffers (forward-backward,
        so that density and velocity, which drive each other, stay in step): the walls'
        state; each fluid particle's acceleration and kick (every particle carried back to
        its own fields); then, with the kicked velocities, each fluid particle's density
        rate, drift and shift; then (a collision changes a velocity the rates read) its
        collision with the obstacles and the box (the safety net); every particle counted for
        the next sort."""
        params.half_dt[None] = 0.5 * dt
        self.mark_near(state.sorted, params, n)
        for i in range(n):
            if state.sorted.kind[i] == WALL:
                self.wall_state(state.sorted, params, grid, i)
        if ti.static(params.solids):
            self.solute_terms.flux_scales(grid, state.sorted, params, n, dt)
        for i in range(n):
            acc = ti.Vector.zero(float, self.force_width)
            if state.sorted.kind[i] != WALL:
                self.pairs(grid, state.sorted, params, i, self.force_term, acc)
            if ti.static(params.solutes):
                self.solute_terms.rate_one(grid, state.sorted, params, i)
            carry_slot(state, i)
            if state.kind[i] != WALL:
                rho_i = state.rho[i]
                a = ti.Vector([acc[0], acc[1]]) / rho_i + self.body_force(params, rho_i)
                a += self.wall_shear(state, params, i, ALL_WALLS)
                state.a[i] = a
                state.v[i] += dt * a
                state.div[i] = acc[2]
                slope = ti.Vector([acc[8], acc[9]])
                if ti.static(self.renormalised):
                    slope = self.renormalised_gradient(acc)
                    state.grad_rho[i] = slope
                shift = self.shift_of(params, state.x[i], state.v[i], acc, dt)
                state.shift[i] = shift
                if ti.static(self.taylor_shift):
                    state.rho[i] += shift.dot(slope)  # the shifted density
        for i in range(n):
            if state.sorted.kind[i] != WALL:
                drho = ti.cast(0.0, float)
                self.pairs(grid, state.sorted, params, i, self.continuity_term, drho)
                state.rho[i] += dt * drho
                state.x[i] += dt * state.v[i] + state.shift[i]
                self.advance_solute(state, params, i, dt)
                self.set_pressure(state, params, i)
            else:
                self.advance_solute(state, params, i, dt)
        for i in range(n):  # after every rate: a collision changes a velocity they read
            if state.kind[i] != WALL:
                settle_one(state, params, grid, obstacles, i, dt, restitution)
            else:
                count_one(grid, state, i)
