"""Time integration: symplectic Euler split into a velocity kick and a position drift.

``v^{n+1} = v^n + a^n dt`` (:func:`kick_one`), then ``x^{n+1} = x^n + v^{n+1} dt``
(:func:`drift_one`): the drift uses the *new* velocity, which makes the scheme symplectic (the
method description's ``r^{n+1} = r^n + v^n dt`` would be explicit Euler).
"""

import taichi as ti


@ti.func
def kick_one(state: ti.template(), i, dt):
    """``v_i += a_i dt``."""
    state.v[i] += state.a[i] * dt


@ti.func
def drift_one(state: ti.template(), i, dt):
    """``x_i += v_i dt``."""
    state.x[i] += state.v[i] * dt


@ti.kernel
def symplectic_euler(state: ti.template(), n: ti.i32, dt: float):
    """Phase 3 alone: kick then drift for the ``n`` live particles."""
    for i in range(n):
        kick_one(state, i, dt)
        drift_one(state, i, dt)
