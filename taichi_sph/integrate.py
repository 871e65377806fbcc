"""Time integration: symplectic Euler split into a velocity kick and a position drift.

``v^{n+1} = v^n + a^n dt`` (:func:`kick`), then ``x^{n+1} = x^n + v^{n+1} dt`` (:func:`drift`):
the drift uses the *new* velocity, which makes the scheme symplectic (the method description's
``r^{n+1} = r^n + v^n dt`` would be explicit Euler).
"""

import taichi as ti


@ti.kernel
def kick(state: ti.template(), n: ti.i32, dt: float):
    """``v += a dt`` for the ``n`` live particles."""
    for i in range(n):
        state.v[i] += state.a[i] * dt


@ti.kernel
def drift(state: ti.template(), n: ti.i32, dt: float):
    """``x += v dt`` for the ``n`` live particles."""
    for i in range(n):
        state.x[i] += state.v[i] * dt
