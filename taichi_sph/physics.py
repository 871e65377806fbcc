"""SPH physics of the method description (after Mueller, Charypar & Gross 2003, 2D form).

Density (the particle itself included, pairs with ``r_ij < h``)::

    rho_i = 4 / (pi h^8) sum_j m_j (h^2 - r_ij^2)^3

Acceleration, with ``q_ij = r_ij / h``, ``p = k (rho - rho_0)`` per group::

    a_i = (1 / rho_i) sum_j f_ij + g
    f_ij = m_j / (pi h^4 rho_j) (1 - q_ij)
           [15 (p_i + p_j) (1 - q_ij) / q_ij x_ij - 40 mu_ij v_ij]

With one group ``p_i + p_j = k (rho_i + rho_j - 2 rho_0)`` and ``mu_ij = mu``: the method's
equation term by term.

Several groups (liquids of different reference densities), and solutions whose density follows
their concentration (:mod:`taichi_sph.solutes`), use the number-density form of
Solenthaler & Pajarola (2008, "Density contrast SPH interfaces"): a particle's density is its
own mass times its number density, ``rho_i = m_i delta_i`` with
``delta_i = 4 / (pi h^8) sum_j (h^2 - r_ij^2)^3``, so a light particle beside heavy ones is
not counted as compressed; the area ``m_j / rho_j`` in ``f_ij`` is then ``1 / delta_j``, the
same for every liquid. Between groups the viscosity is the harmonic mean
``mu_ij = 2 mu_i mu_j / (mu_i + mu_j)`` (the series rule of Morris, Fox & Zhu 1997; zero if
either liquid is inviscid). With one group both reduce to the method's equations exactly (the
code takes the one-group branch at compile time, so results are bit for bit those of the
single-liquid method). It is computed through the smoothing functions it is made of
(:mod:`taichi_sph.smoothing`)::

    f_ij = m_j / rho_j [ -(p_i + p_j) / 2 grad W_spiky(x_ij) + mu_ij lap W_visc(r_ij) v_ji ]

since ``grad W_spiky = -30 / (pi h^5) (h - r)^2 x_ij / r`` and
``lap W_visc = 40 / (pi h^5) (h - r)``; the pressure part is zero for coincident particles.

The method's ``(p_i + p_j)`` (Mueller's ``(p_i + p_j) / 2`` symmetrisation) is half of a
pressure gradient: on a regular lattice a linear pressure gives ``0.5 M grad p / rho`` with
``M`` the discrete moment of the spiky gradient (0.876 at ``h = 2.1`` spacings). The opt-in
``consistent`` pressure term replaces it with ``2 (p_i rho_j / rho_i + p_j rho_i / rho_j)``,
i.e. the usual ``p_i / rho_i^2 + p_j / rho_j^2`` form, which gives ``M grad p / rho``; with
several groups it is ``2 (p_i delta_j / delta_i + p_j delta_i / delta_j)``, Solenthaler and
Pajarola's ``p_i / delta_i^2 + p_j / delta_j^2``.
"""

import taichi as ti

from .smoothing import grad_w_spiky, lap_w_viscosity, w_poly6
from .spatial_hash import for_each_ghost, for_each_neighbour
from .state import DIM


@ti.func
def density_term(
    state: ti.template(), model: ti.template(), i, j, x_ij, r2, flip, acc: ti.template()
):
    """``m_j W_poly6(r_ij)``: one pair's share of ``rho_i``; with several groups
    ``W_poly6(r_ij)``, a share of the number density ``delta_i`` (see :func:`density_loop`)."""
    if ti.static(model.number_density and model.solids):
        acc += state.phi[j] * w_poly6(r2, model.h[None])  # a dissolving solid fades out
    elif ti.static(model.number_density):
        acc += w_poly6(r2, model.h[None])
    else:
        acc += particle_mass(state, model, j) * w_poly6(r2, model.h[None])


@ti.func
def harmonic_mean(a, b):
    """``2 a b / (a + b)``, zero when both are zero: the series rule for a coefficient
    (viscosity, diffusivity) between two materials."""
    out = ti.cast(0.0, float)
    if a + b > 0:
        out = 2.0 * a * b / (a + b)
    return out


@ti.func
def viscosity_between(model: ti.template(), state: ti.template(), i, j):
    """``mu_ij``: the group's ``mu``, or the harmonic mean of two groups' viscosities."""
    mu_ij = model.mu[0]
    if ti.static(model.n_groups > 1):
        mu_ij = harmonic_mean(model.mu[state.group[i]], model.mu[state.group[j]])
    return mu_ij


@ti.func
def particle_mass(state: ti.template(), model: ti.template(), j):
    """Mass of particle ``j``: its group's ``m``; with solutes ``m (1 + beta C_j)``, so that a
    particle keeps its volume while its density follows ``rho_0 (1 + beta C)`` and brine is
    heavier than water (see :mod:`taichi_sph.solutes`). A compile-time ``m_0`` for one group
    without solutes."""
    m = model.mass[0]
    if ti.static(model.solutes):
        m = state.mass[j]  # kept up to date by taichi_sph.solutes.advance_one
    elif ti.static(model.n_groups > 1):
        m = model.mass[state.group[j]]
    return m


@ti.func
def pressure(model: ti.template(), g, rho):
    """Equation of state ``p = k (rho - rho_0)`` of group ``g``."""
    return model.k[g] * (rho - model.rho0[g])


@ti.func
def pressure_of(state: ti.template(), model: ti.template(), i):
    """``p_i``; with solutes ``k (rho - rho_0 (1 + beta C_i))`` (see :mod:`taichi_sph.solutes`)."""
    g = state.group[i]
    p = ti.cast(0.0, float)
    if ti.static(model.solutes):
        rest = model.rho0[g] * (1.0 + model.expansion[g] * state.conc[i])
        p = model.k[g] * (state.rho[i] - rest)
    else:
        p = pressure(model, g, state.rho[i])
    return p


@ti.func
def force_term(
    state: ti.template(), model: ti.template(), i, j, x_ij, r2, flip, acc: ti.template()
):
    """The method's ``f_ij`` (force per unit area): pressure plus viscosity; zero for ``j = i``
    itself (but not for its mirror image, whose ``x_ij`` is not zero)."""
    if j != i or flip.min() < 0:
        h = model.h[None]
        r = ti.sqrt(r2)
        p_sum = state.p[i] + state.p[j]
        if ti.static(model.consistent_pressure):
            # 2 (p_i rho_j / rho_i + p_j rho_i / rho_j): with the 1 / (rho_i rho_j) below,
            # the gradient form 2 (p_i / rho_i^2 + p_j / rho_j^2) of Monaghan (1992)
            if ti.static(model.number_density):  # delta_j / delta_i = vol_i / vol_j
                vol_i = state.vol[i]
                vol_j = state.vol[j]
                p_sum = 2.0 * (state.p[i] * vol_i / vol_j + state.p[j] * vol_j / vol_i)
            else:
                rho_i = state.rho[i]
                rho_j = state.rho[j]
                p_sum = 2.0 * (state.p[i] * rho_j / rho_i + state.p[j] * rho_i / rho_j)
        mu_ij = viscosity_between(model, state, i, j)
        v_j = flip * state.v[j]  # a real neighbour, or an image with free slip
        if ti.static(model.no_slip):  # noqa: SIM102 (the outer condition is compile-time)
            if flip.min() < 0:
                v_j = -state.v[j]  # no slip: the image moves against its original
        push = -0.5 * p_sum * grad_w_spiky(x_ij, r, h)
        drag = mu_ij * lap_w_viscosity(r, h) * (v_j - state.v[i])
        if ti.static(model.solids):
            acc += (state.phi[j] * state.vol[j]) * (push + drag)
        else:
            acc += state.vol[j] * (push + drag)


@ti.func
def derive_pressure_and_area(state: ti.template(), model: ti.template(), i):
    """``p_i = k (rho_i - rho_0)`` and ``vol_i = m_i / rho_i``: once per particle and step,
    not once per pair."""
    state.p[i] = pressure_of(state, model, i)
    if ti.static(model.solids):  # a dissolved solid alone has no density and no area
        state.vol[i] = particle_mass(state, model, i) / state.rho[i] if state.rho[i] > 0 else 0.0
    else:
        state.vol[i] = particle_mass(state, model, i) / state.rho[i]


@ti.func
def pressure_and_area(state: ti.template(), model: ti.template(), n):
    """:func:`derive_pressure_and_area` for the ``n`` live particles (when ``rho`` may have
    been set other than by :func:`density_loop`)."""
    for i in range(n):
        derive_pressure_and_area(state, model, i)


@ti.func
def density_loop(state: ti.template(), model: ti.template(), grid: ti.template(), n):
    """``rho_i`` for the ``n`` live particles (the hash must be current), with the pressure
    and area that the acceleration derives from it (:func:`pressure_and_area`). With several
    groups (or a concentration-dependent mass) the pair sum is the number density and
    ``rho_i = m_i delta_i``."""
    for i in range(n):
        rho = ti.cast(0.0, float)
        for_each_neighbour(grid, state, model, i, density_term, rho)
        if ti.static(model.number_density):
            rho *= particle_mass(state, model, i)
        state.rho[i] = rho
        derive_pressure_and_area(state, model, i)


@ti.func
def acceleration_one(state: ti.template(), model: ti.template(), grid: ti.template(), i):
    """``a_i = (1 / rho_i) sum_j f_ij + g`` (densities, pressures and areas must be
    current)."""
    f = ti.Vector.zero(float, DIM)
    for_each_neighbour(grid, state, model, i, force_term, f)
    state.a[i] = f / state.rho[i] + model.gravity[None]


@ti.func
def acceleration_loop(state: ti.template(), model: ti.template(), grid: ti.template(), n):
    """:func:`acceleration_one` for the ``n`` live particles."""
    for i in range(n):
        acceleration_one(state, model, grid, i)


@ti.kernel
def compute_density(state: ti.template(), model: ti.template(), grid: ti.template(), n: ti.i32):
    """Phase 1 alone: :func:`density_loop`."""
    density_loop(state, model, grid, n)


@ti.kernel
def compute_acceleration(
    state: ti.template(), model: ti.template(), grid: ti.template(), n: ti.i32
):
    """Phase 2 alone: :func:`acceleration_loop`, after the pressures and areas."""
    pressure_and_area(state, model, n)
    acceleration_loop(state, model, grid, n)


@ti.func
def floor_force_term(
    state: ti.template(), model: ti.template(), i, j, x_ij, r2, flip, acc: ti.template()
):
    """``f_ij`` from the images mirrored across the floor (below ``x_i``) alone."""
    if flip[1] < 0 and x_ij[1] > 0:
        force_term(state, model, i, j, x_ij, r2, flip, acc)


@ti.kernel
def floor_force(state: ti.template(), model: ti.template(), grid: ti.template(), n: ti.i32):
    """Force of the mirrored floor on the fluid, ``sum_i m_i / rho_i sum_ghosts f_ij`` (N/m),
    into ``state.vector_sum``."""
    state.vector_sum[None] = ti.Vector.zero(float, DIM)
    pressure_and_area(state, model, n)
    for i in range(n):
        f = ti.Vector.zero(float, DIM)
        for_each_ghost(grid, state, model, i, floor_force_term, f)
        state.vector_sum[None] += model.mass[state.group[i]] / state.rho[i] * f
