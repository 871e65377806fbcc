"""The state of delta-SPH's wall particles (Adami, Hu & Adams 2012), extrapolated from the
fluid in their support at each step:

- pressure ``p_w = sum_f (p_f + rho_f g . x_wf) W_wf / sum_f W_wf`` and density ``rho0 + p_w
  / c0^2`` (``rho0`` and ``c0^2`` the same weighted averages of the fluid's);
- velocity, the one the viscous terms see, from the fluid's Shepard velocity ``v~ = sum_f v_f
  W_wf / sum_f W_wf`` and the wall's normal ``n``, as the mirrored ghost particles of
  delta-SPH carry it (Colagrossi & Landrini 2003; Marrone et al. 2011): with ``no_slip``
  ``-v~`` (both components reversed: no tangential slip), with ``free_slip`` and
  ``wall_function`` ``v~ - 2 (v~ . n) n`` (only the normal one: the wall takes no shear, but
  the artificial viscosity damps a particle's motion into it and out of it as it does
  between fluid particles; a fluid particle alone by a wall had bounced on it undamped,
  VALIDATION.md). ``n`` points from the wall into the fluid: an obstacle's particle's
  ``face`` vector, a tank wall's way back into the box (``clamp(x, lower, upper) - x``,
  diagonal at the corners). A dissolving solid's particles have no normal (their ``v~`` is
  kept): with ``free_slip`` and ``wall_function`` they take no part in the viscous terms, as
  all walls did before (:meth:`~.delta_terms.DeltaPairTerms.force_pair`).

The tank's walls are at rest; nothing here moves them."""

import taichi as ti

from ..fields import WALL
from ..neighbours import for_each_neighbour
from ..wendland import w_wendland


@ti.func
def wall_normal(x, face, lower, upper):
    """The unit normal from a wall particle at ``x`` into the fluid: along its ``face``
    vector (an obstacle's), else back into the box ``lower``-``upper``; zero for a particle
    inside the box without a face (a solid's)."""
    way = face
    if face.dot(face) == 0:
        way = ti.min(ti.max(x, lower), upper) - x
    length = way.norm()
    return ti.select(length > 0, way / ti.max(length, 1e-30), ti.Vector.zero(float, 2))


@ti.data_oriented
class DeltaWalls:
    """A base of :class:`~taichi_sph.core.schemes.delta_sph.DeltaSPH` (whose static
    ``no_slip`` flag it reads, and its ``sees`` and ``reference_of``)."""

    @ti.func
    def wall_term(
        self, state: ti.template(), params: ti.template(), i, j, x_ij, r2, flip, acc: ti.template()
    ):
        """For wall particle ``i``: the weights of fluid particle ``j`` in its extrapolated
        pressure, velocity and density (``acc``: [sum W (p + rho g . x_wf), sum W v (2),
        sum W, sum W rho0, sum W c0^2])."""
        if state.kind[j] != WALL:  # noqa: SIM102 (no short circuit: the sight test after)
            if self.sees(state, params, i, j):
                w = w_wendland(ti.sqrt(r2), params.h[None])
                g = state.group[j]
                p = state.p[j] + state.rho[j] * params.gravity[None].dot(x_ij)
                c0 = params.c0[g]
                v = state.v[j]
                ref = self.reference_of(state, params, j)
                acc += w * ti.Vector([p, v[0], v[1], 1.0, ref, c0 * c0])

    @ti.func
    def wall_state(self, state: ti.template(), params: ti.template(), grid: ti.template(), i):
        """Wall particle ``i``'s pressure, density and velocity from the fluid (module
        text); with no fluid in its support, ``rho0`` of the first liquid at rest."""
        acc = ti.Vector.zero(float, 6)
        for_each_neighbour(grid, self, state, params, i, self.wall_term, acc)
        p = ti.cast(0.0, float)
        rho = params.reference_density[0]
        v = ti.Vector.zero(float, 2)
        if acc[3] > 0:
            p = acc[0] / acc[3]
            rho = acc[4] / acc[3] + p / (acc[5] / acc[3])
            v = ti.Vector([acc[1], acc[2]]) / acc[3]  # the fluid's Shepard velocity
            if ti.static(self.no_slip):
                v = -v
            else:
                n = wall_normal(state.x[i], state.face[i], params.lower[None], params.upper[None])
                v -= 2.0 * v.dot(n) * n
        state.p[i] = p
        state.rho[i] = rho
        state.v[i] = v
