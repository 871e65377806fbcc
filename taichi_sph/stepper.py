"""A whole time step in one kernel launch.

The method's step is four phases: density, acceleration, symplectic Euler, wall collision
(the spatial hash rebuilt first). :class:`~taichi_sph.ParticleSystem` exposes each phase as a
kernel of its own; :func:`fused_step` runs the same arithmetic on the same particles in the same
order as the parallel loops of one kernel, which removes the per-launch cost (about 0.1-0.2 ms
a launch on the CPU) without changing a single result, and has as few loops as it can, since
each parallel loop costs 50-100 us of thread hand-over here whatever its size (a
40,000-particle step takes about 4.5 ms):

- the hash sorts the particles into the state's buffers (:attr:`ParticleState.sorted`) and
  the density and acceleration are computed there;
- each particle then finishes its step in the loop that computed its acceleration
  (:func:`finish_one`): its reordered fields are carried back into the state's own ones, it is
  kicked and drifted, it collides with the obstacles and walls, and it is counted into the hash
  for the next step. (Integration reads only particle ``i``'s own acceleration and writes only
  the state's own fields, which no neighbour loop reads, so no particle sees a neighbour's
  next state.)

With solutes their rates need every particle's concentration and density of this step, so the
finish gets a loop of its own after them.
"""

import taichi as ti

from .boundaries import collide_all_one
from .integrate import integrate_one
from .physics import acceleration_loop, acceleration_one, density_loop
from .solutes import solute_rates_loop
from .spatial_hash import count_one, sort_into_buffers
from .state import carry_slot


@ti.func
def finish_one(
    state: ti.template(),
    model: ti.template(),
    grid: ti.template(),
    obstacles: ti.template(),
    i,
    dt,
    restitution,
):
    """Particle ``i``'s step after its acceleration: carried back from the buffers, kicked and
    drifted (a solid does not move: its collision is then a no-op), collided, and counted."""
    carry_slot(state, i)
    integrate_one(state, model, i, dt)
    collide_all_one(state, model, obstacles, i, restitution, dt)
    count_one(grid, state, i)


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
    """One step of ``n`` particles that the hash has counted at their positions: sort,
    density, acceleration, kick, drift, obstacles and walls; leaves them counted at their new
    positions."""
    sort_into_buffers(grid, state, n, False)
    density_loop(state.sorted, model, grid, n)
    if ti.static(model.solutes):
        acceleration_loop(state.sorted, model, grid, n)
        solute_rates_loop(state.sorted, model, grid, n, dt)
        for i in range(n):
            finish_one(state, model, grid, obstacles, i, dt, restitution)
    else:
        for i in range(n):
            acceleration_one(state.sorted, model, grid, i)
            finish_one(state, model, grid, obstacles, i, dt, restitution)
