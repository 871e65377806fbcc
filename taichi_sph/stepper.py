"""A whole time step in one kernel launch.

The method's step is four phases: density, acceleration, symplectic Euler, wall collision
(the spatial hash rebuilt first). :class:`~taichi_sph.ParticleSystem` exposes each phase as a
kernel of its own; :func:`fused_step` runs the same loops, in the same order, as the
consecutive parallel loops of one kernel, which removes the per-launch cost (about 0.1-0.2 ms
a launch on the CPU, a quarter of a 40,000-particle step) without changing a single result.
Integration and the walls act on each particle alone, so they share one loop.
"""

import taichi as ti

from .boundaries import collide_all_one
from .integrate import integrate_one
from .physics import acceleration_loop, density_loop
from .solutes import solute_rates_loop
from .spatial_hash import rebuild_hash


@ti.kernel
def fused_step(
    state: ti.template(),
    model: ti.template(),
    grid: ti.template(),
    obstacles: ti.template(),
    n: ti.i32,
    dt: float,
    restitution: float,
):
    """Rebuild the hash, then density, acceleration, kick, drift, obstacles and walls for ``n``
    particles."""
    rebuild_hash(grid, state, n)
    density_loop(state, model, grid, n)
    acceleration_loop(state, model, grid, n)
    if ti.static(model.solutes):
        solute_rates_loop(state, model, grid, n, dt)
    for i in range(n):
        integrate_one(state, model, i, dt)  # a solid does not move: its collision is a no-op
        collide_all_one(state, model, obstacles, i, restitution, dt)
