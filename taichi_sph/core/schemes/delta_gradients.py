"""What a delta-SPH fluid particle's gradient sums become (:meth:`~taichi_sph.core.schemes.
delta_terms.DeltaPairTerms.force_term` gathers them): its density gradient, plain or
renormalised, and its shift (:mod:`taichi_sph.core.schemes.delta_sph` has the equations).

The renormalised gradient (Randles & Libersky 1996; Antuono et al. 2010) divides the plain
one by ``L_a = sum_b V_b x_ba (x) grad W_ab`` (a 2 x 2 matrix, the identity in a full
support), so that it is exact for a linear density field in a support the free surface cuts
too; ``diffusion = "renormalised"`` takes the linear part of the field out of the density
diffusion with it."""

import taichi as ti

from ..sight import blocked

SHIFT_R = 0.2
"""``R`` of the shifting's anti-clustering term (Sun et al. 2017)."""
SHIFT_POWER = 4
"""``n`` of the shifting's anti-clustering term."""
SHIFT_LIMIT = 0.25
"""The largest shift in a step, in particle spacings: a safety limit (a dam break's largest is
below 0.015) for a particle the sums flung, as one alone against a wall."""
RENORMALISE_MIN_DET = 0.1
"""The smallest ``det L`` (1.0 in a full support, 0.37 for a particle on a flat free surface
of a square lattice at ``h = 1.5`` spacings) at which the renormalised density gradient is
used."""


@ti.data_oriented
class DeltaGradients:
    """A base of :class:`~taichi_sph.core.schemes.delta_terms.DeltaPairTerms` (whose static
    ``shifting``, ``several_liquids``, ``renormalised`` and ``obstacle_walls`` flags they
    read, and whose ``reference_gap`` the density slope takes with solutes)."""

    @ti.func
    def shift_of(self, params: ti.template(), x, v, acc, dt):
        """The shift of a particle at ``x`` moving at ``v`` from :meth:`force_term`'s sums:
        none at the free surface (``div r`` below ``free_surface``), along the surface only
        within the support of a surface particle or below ``near_surface``, the whole of it
        elsewhere; at most ``SHIFT_LIMIT`` spacings, and none that would carry the particle
        through an obstacle."""
        shift = ti.Vector.zero(float, 2)
        if ti.static(self.shifting):
            h = params.h[None]
            speed = v.norm()
            scale = params.shift_coefficient[None] * h * speed * dt
            shift = -scale * ti.Vector([acc[3], acc[4]])
            colour = ti.Vector([acc[6], acc[7]])
            div = acc[2]
            if div < params.fs[None]:
                shift = ti.Vector.zero(float, 2)
            elif (acc[5] > 0 or div < params.near[None]) and colour.norm() > 0:
                normal = -colour / colour.norm()
                shift -= shift.dot(normal) * normal
            limit = SHIFT_LIMIT * ti.sqrt(params.wall_volume[None])
            if shift.norm() > limit:
                shift *= limit / shift.norm()
            if ti.static(self.obstacle_walls):  # noqa: SIM102 (compile-time); the collision
                if blocked(params.obstacles, x, x + shift, True):  # sweeps from x + shift
                    shift = ti.Vector.zero(float, 2)
        return shift

    @ti.func
    def density_slope(self, state: ti.template(), params: ti.template(), i, j, vol_grad, wall):
        """Pair ``j``'s share of particle ``i``'s density gradient ``sum_j (rho_j - rho_i)
        V_j grad W_ij`` (of the excess over each one's reference with solutes; of its own
        liquid's particles alone with several liquids or the renormalised diffusion, since the
        walls' densities are the fluid's extrapolated pressure, not its field)."""
        slope = (state.rho[j] - state.rho[i]) * vol_grad
        if ti.static(params.solutes):  # the excess over each one's reference
            slope += self.reference_gap(state, params, i, j) * vol_grad
        if ti.static(self.several_liquids or self.renormalised):  # its own liquid's only
            other = wall | self.other_group(params, state.group[i], state.group[j])
            slope = ti.select(other, ti.Vector.zero(float, 2), slope)
        return slope

    @ti.func
    def renormalised_gradient(self, acc):
        """The density gradient renormalised by ``L`` (Randles & Libersky 1996; Antuono et
        al. 2010), ``<grad rho>^L = L^-1 sum_j (rho_j - rho_i) V_j grad W_ij``, from
        :meth:`force_term`'s sums: exact for a linear density field, with the support cut by
        the free surface too; zero where ``L`` is too ill-conditioned to invert (a particle
        with few neighbours, a splash), where the diffusion keeps the plain difference."""
        slope = ti.Vector([acc[8], acc[9]])
        det = acc[10] * acc[12] - acc[11] * acc[11]
        out = ti.Vector.zero(float, 2)
        if det > RENORMALISE_MIN_DET:
            out = (
                ti.Vector(
                    [
                        acc[12] * slope[0] - acc[11] * slope[1],
                        acc[10] * slope[1] - acc[11] * slope[0],
                    ]
                )
                / det
            )
        return out
