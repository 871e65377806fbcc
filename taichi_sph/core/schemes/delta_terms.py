"""The pair terms of delta-SPH (:mod:`taichi_sph.core.schemes.delta_sph` has the
equations): what each neighbour ``j`` adds to a fluid particle's acceleration, free-surface
and shifting sums, and to its density rate (a wall particle's extrapolated state is
:mod:`.delta_walls`'). Each is a neighbour-visitor body of
:func:`~taichi_sph.core.neighbours.for_each_candidate` (through
:meth:`~taichi_sph.core.schemes.delta_walk.DeltaPairWalk.pairs`)."""

import taichi as ti

from ..fields import WALL
from ..solutes import advance_one
from ..wall_function import FACES, box_wall_shear, segment_wall_shear, tank_walls
from ..wendland import grad_factor_wendland, w_wendland, wendland_pair
from .delta_gradients import SHIFT_POWER, SHIFT_R, DeltaGradients
from .delta_walk import DeltaPairWalk

VISCOUS_ETA = 0.1
"""``eta`` in smoothing lengths: keeps the viscous pair weights finite for close pairs."""


@ti.data_oriented
class DeltaPairTerms(DeltaGradients, DeltaPairWalk):
    """The pair terms, a base of :class:`~taichi_sph.core.schemes.delta_sph.DeltaSPH` (whose
    static ``shifting`` flag they read)."""

    @ti.func
    def background(self, params: ti.template(), x):
        """With ``subtract_hydrostatic``, the hydrostatic pressure ``p_h = rho_h g . (x -
        x_lid)`` of the lightest liquid (``rho_h``) under the tank's lid (``x_lid = (0,
        y_lid)``: a fixed point, so that ``grad p_h = rho_h g`` whatever the direction of
        gravity), else 0. The momentum
        equation then takes ``p - p_h`` and the body force ``g (1 - rho_h / rho)``: the same
        flow (``grad p_h = rho_h g``), but the pressure that a disordered particle cloud turns
        into noise, ``(p_a + p_b) sum V_b grad W``, is that of the density differences rather
        than of the whole depth (a lock-exchange current on the floor, at 50 times the
        background pressure of its buoyancy, ran at half its speed). Only for a tank filled
        to its lid: at a free surface ``p - p_h`` is not zero. Pressures stored and read
        (probes, walls) stay ``p``; the floor force is then of ``p - p_h``."""
        out = ti.cast(0.0, float)
        if ti.static(self.subtract_hydrostatic):
            lid = ti.Vector([0.0, params.lid[None]])
            out = params.background_density[None] * params.gravity[None].dot(x - lid)
        return out

    @ti.func
    def body_force(self, params: ti.template(), rho):
        """Gravity, less the buoyancy of :meth:`background`'s pressure."""
        g = params.gravity[None]
        if ti.static(self.subtract_hydrostatic):
            g *= 1.0 - params.background_density[None] / rho
        return g

    @ti.func
    def wall_shear(self, state: ti.template(), params: ti.template(), i, walls: ti.template()):
        """With the ``wall_function`` wall model, fluid particle ``i``'s acceleration from the
        stress of the tank's walls ``walls`` and, where they include ``FACES``, of the
        obstacles' faces (:mod:`taichi_sph.core.wall_function`), else 0."""
        out = ti.Vector.zero(float, 2)
        if ti.static(self.friction):
            g = state.group[i]
            nu = params.viscosity[g] / params.reference_density[g]
            closest = 0.5 * ti.sqrt(params.wall_volume[None])  # the first row's distance
            lower, upper = params.lower[None], params.upper[None]
            support = self.support(params)
            x, v = state.x[i], state.v[i]
            box = ti.static(tank_walls(walls))
            out = box_wall_shear(x, v, lower, upper, support, nu, closest, box)
            if ti.static(self.obstacle_walls and FACES in walls):  # noqa: SIM102 (compile-time)
                if state.near[i]:
                    out += segment_wall_shear(params.obstacles, x, v, support, nu, closest)
        return out

    @ti.func
    def reference_of(self, state: ti.template(), params: ti.template(), i):
        """Particle ``i``'s reference density ``rho0 (1 + beta C_i)`` (``rho0`` without
        solutes)."""
        g = state.group[i]
        ref = params.reference_density[g]
        if ti.static(params.solutes):
            ref *= 1.0 + params.solutal_expansion[g] * state.conc[i]
        return ref

    @ti.func
    def reference_gap(self, state: ti.template(), params: ti.template(), i, j):
        """``rho0_i - rho0_j`` of the particles' references (0 without solutes)."""
        gap = ti.cast(0.0, float)
        if ti.static(params.solutes):
            gap = self.reference_of(state, params, i) - self.reference_of(state, params, j)
        return gap

    @ti.func
    def advance_solute(self, state: ti.template(), params: ti.template(), i, dt):
        """With solutes, particle ``i``'s concentration (and solution mass) or, for a solid,
        its fraction left and area ``phi dx^2`` (:func:`~taichi_sph.core.solutes.advance_one`);
        a liquid particle's density follows its reference ``rho0 (1 + beta C)``, so that a
        change of ``C`` is no compression."""
        if ti.static(params.solutes):
            g = state.group[i]
            if params.solid[g] != 0:
                advance_one(state, params, i, dt)
                state.vol[i] = state.phi[i] * params.wall_volume[None]
            elif state.kind[i] != WALL:
                before = self.reference_of(state, params, i)
                advance_one(state, params, i, dt)
                state.rho[i] += self.reference_of(state, params, i) - before

    @ti.func
    def solid_area(self, state: ti.template(), params: ti.template(), s):
        """A solid particle's lattice area ``dx^2`` (its ``vol`` is ``phi dx^2``, its weight in
        the pair sums; the flux has its own ``sqrt(phi)``)."""
        return params.wall_volume[None]

    @ti.func
    def grad_w(self, x_ij, r, h):
        """``grad W`` of Wendland C2 (the solute Laplacian's)."""
        return grad_factor_wendland(r, h) * x_ij

    @ti.func
    def weight(self, r2, h):
        """Wendland C2."""
        return w_wendland(ti.sqrt(r2), h)

    @ti.func
    def force_term(
        self, state: ti.template(), params: ti.template(), i, j, x_ij, r2, flip, acc: ti.template()
    ):
        """:meth:`force_pair` of the pairs that count (:meth:`add_pair`)."""
        self.add_pair(state, params, i, j, x_ij, r2, self.force_pair, acc)

    @ti.func
    def continuity_term(
        self, state: ti.template(), params: ti.template(), i, j, x_ij, r2, flip, acc: ti.template()
    ):
        """:meth:`continuity_pair` of the pairs that count (:meth:`add_pair`)."""
        self.add_pair(state, params, i, j, x_ij, r2, self.continuity_pair, acc)

    @ti.func
    def force_pair(self, state: ti.template(), params: ti.template(), i, j, x_ij, r2):
        """For fluid particle ``i``: pair ``j``'s share of [``rho_i`` times its acceleration
        less gravity (pressure, the liquid's viscosity, the artificial viscosity; walls by
        their extrapolated state) (2), div r, the shifting sum (2), 1 if ``j`` was at the free
        surface at the last step, the lattice gradient (2), the density gradient (2)].

        Each term is written with ``V_j = m_j / rho_j`` (the ``vol`` field) and leaves the
        common ``1 / rho_i`` to the particle, so that a pair costs one division. Written
        without branches, every load first and ``ti.select`` for the rest, so that the
        chunked walk vectorises it (:meth:`chunked`). Every term but the free-surface count
        carries the Wendland function or its gradient ``F x_ij``, zero outside the support
        and for ``j == i``, so that only the count masks itself (:meth:`add_pair`)."""
        h = params.h[None]
        wf = wendland_pair(ti.sqrt(r2), h)
        f = wf[1]
        vol_j = state.vol[j]
        vf = vol_j * f  # V_j F: V_j grad W = vf x_ij
        wall = state.kind[j] == WALL
        gi, gj = state.group[i], state.group[j]
        p_ij = state.p[i] + state.p[j]
        if ti.static(self.subtract_hydrostatic):
            p_ij -= self.background(params, state.x[i]) + self.background(params, state.x[j])
        v_ij = state.v[i] - state.v[j]
        # the momentum's share, vf (a x_ij + b v_ij): pressure and artificial viscosity
        # along x_ij, the liquid's viscosity along v_ij
        # (a wall by the velocity it carries for them: delta_walls)
        viscous = self.viscous_pair(state, params, i, j, x_ij, r2, v_ij)
        if ti.static(params.solids and not self.no_slip):  # a solid has no normal to mirror in
            viscous = ti.select(wall & (params.solid[gj] != 0), ti.Vector.zero(float, 2), viscous)
        s = vf * ((viscous[0] - p_ij) * x_ij + viscous[1] * v_ij)
        terms = ti.Vector.zero(float, self.force_width)
        terms[0], terms[1], terms[2] = s[0], s[1], -vf * r2  # ..., div r
        if ti.static(self.taylor_shift or self.renormalised):
            slope = self.density_slope(state, params, i, j, vf * x_ij, wall)
            terms[8], terms[9] = slope[0], slope[1]
        if ti.static(self.shifting):
            ratio = wf[0] * params.inv_w_dx[None]
            area = params.wall_volume[None]  # the lattice's own area, not m / rho
            if ti.static(params.solids):  # a solid's: phi dx^2
                area = ti.select(wall, vol_j, area)
            lattice = (area * f) * x_ij
            shift = (1.0 + SHIFT_R * ratio**SHIFT_POWER) * lattice
            counts = not wall
            if ti.static(self.chunked(params)):
                counts = self.inside(params, r2) & (j != i) & (not wall)
            surface = ti.select(counts & (state.div[j] < params.fs[None]), 1.0, 0.0)
            terms[3], terms[4], terms[5] = shift[0], shift[1], surface
            terms[6], terms[7] = lattice[0], lattice[1]
        if ti.static(self.renormalised):
            # L = sum_j V_j x_ji (x) grad W_ij = -f V_j x_ij (x) x_ij, over the same
            # neighbours as the slope
            weight = ti.select(wall | self.other_group(params, gi, gj), 0.0, -vf)
            terms[10] = weight * x_ij[0] * x_ij[0]
            terms[11] = weight * x_ij[0] * x_ij[1]
            terms[12] = weight * x_ij[1] * x_ij[1]
        return terms

    @ti.func
    def viscous_pair(self, state: ti.template(), params: ti.template(), i, j, x_ij, r2, v_ij):
        """:meth:`force_pair`'s viscous coefficients ``[a, b]``: the share ``V_j F (a x_ij +
        b v_ij)`` of the artificial viscosity (along ``x_ij``) and the liquid's (along
        ``v_ij``)."""
        h = params.h[None]
        gi = state.group[i]
        inv_soft = 1.0 / (r2 + VISCOUS_ETA * VISCOUS_ETA * h * h)
        mu = 2.0 * params.viscosity[gi]
        if ti.static(self.several_liquids):
            mu = params.viscosity[gi] + params.viscosity[state.group[j]]
        art = params.alpha[None] * h * params.c0[gi] * params.reference_density[gi]
        return inv_soft * ti.Vector([art * v_ij.dot(x_ij), mu * r2])

    @ti.func
    def continuity_pair(self, state: ti.template(), params: ti.template(), i, j, x_ij, r2):
        """For fluid particle ``i``: pair ``j``'s share of its density rate at the half step,
        with the velocities just kicked (``v_live``; a wall's own is zero) and the pair's
        separation at the half step, ``x_ij + v_ij dt / 2`` (the midpoint rule, second order;
        the pair itself was found at the whole step); with ``shift_density = "continuity"``
        the pair's shifts are part of its motion, ``v_ij + (dr_i - dr_j) / dt``.
        ``m_j = rho_j V_j`` for fluid and wall particles alike; with several liquids, a
        neighbour of another liquid or a wall counts as ``rho_i V_j`` (each liquid keeps its
        own density across an interface: Hu & Adams 2006, Grenier et al. 2009), since ``c0^2``
        times the density jump would otherwise drown the buoyancy that drives the flow.
        Without branches, as :meth:`force_pair`; zero for ``j == i`` (``v_ij = 0``,
        ``x_ij = 0``) and, by a mask on ``r2``, for a candidate outside the support at the
        whole step (the half-step separation may lie inside it)."""
        h = params.h[None]
        fluid = state.kind[j] != WALL
        zero = ti.Vector.zero(float, 2)
        v_ij = state.v_live[i] - ti.select(fluid, state.v_live[j], zero)
        if ti.static(self.moving_shift):  # the pair's whole motion
            half_dt = params.half_dt[None]  # (a rate at an instant has no step)
            moved = state.shift[i] - ti.select(fluid, state.shift[j], zero)
            v_ij += ti.select(half_dt > 0, moved / (2.0 * ti.max(half_dt, 1e-30)), zero)
        half = x_ij + params.half_dt[None] * v_ij
        f = grad_factor_wendland(ti.sqrt(half.dot(half)), h)
        if ti.static(self.chunked(params)):  # (the pair, found at the whole step)
            f = ti.select(self.inside(params, r2), f, 0.0)
        vol_j = state.vol[j]
        gi, gj = state.group[i], state.group[j]
        rho_j = state.rho[j]
        gap = self.reference_gap(state, params, i, j)
        if ti.static(params.solutes):  # a neighbour's excess over its rho0 (1 + beta C)
            solid = params.solid[gj] != 0  # a solid, by its area phi dx^2
            rho_j = ti.select(fluid, rho_j + gap, ti.select(solid, state.rho[i], rho_j))
        if ti.static(self.several_liquids):  # another liquid, or a wall: by its volume
            rho_j = ti.select((not fluid) | (gj != gi), state.rho[i], rho_j)
        c0 = params.c0[gi]  # density diffusion, within one liquid:
        jump = state.rho[i] - state.rho[j] - gap  # of the excesses over the references
        hydro = params.reference_density[gi] / (c0 * c0) * params.gravity[None].dot(half)
        diff = 2.0 * (jump - hydro)  # less the hydrostatic difference
        if ti.static(self.renormalised):  # less the linear part of the field
            cut = True
            if ti.static(self.cut):  # only where the free surface cuts a support
                cut = ti.min(state.div[i], state.div[j]) < params.cut_div[None]
            linear = (state.grad_rho[i] + state.grad_rho[j]).dot(half)
            diff = ti.select(cut, 2.0 * jump - linear, diff)
        diffusion = ti.select(fluid & (not self.other_group(params, gi, gj)), diff, 0.0)
        rate = rho_j * v_ij.dot(half) + params.delta[None] * h * c0 * diffusion
        return (f * vol_j) * rate

    @ti.func
    def floor_term(
        self, state: ti.template(), params: ti.template(), i, j, x_ij, r2, flip, acc: ti.template()
    ):
        """:meth:`force_term` of the wall particles below the floor alone."""
        if state.kind[j] == WALL and state.x[j][1] < params.lower[None][1]:
            self.force_term(state, params, i, j, x_ij, r2, flip, acc)
