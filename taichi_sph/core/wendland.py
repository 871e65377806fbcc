"""The Wendland C2 smoothing function in 2D, with support ``2h`` (Wendland 1995; the 2D
normalisation of Dehnen & Aly 2012, Table 1).

``W(r) = 7 / (4 pi h^2) (1 - q/2)^4 (2q + 1)`` for ``q = r / h < 2``, whose integral over
the plane is 1 (``int 2 pi r W dr = 2 pi sigma h^2 (2/7)``). Its gradient with respect to
``x_i`` is ``grad W = F(r) x_ij`` with ``F = W'(r) / r = -5 sigma (1 - q/2)^3 / h^2``, which is
how the pair terms use it (``x_ij . grad W = F r^2``). Some codes' documentation gives
``40 / (7 pi)``, the cubic spline's factor, for ``sigma h^2``: that is wrong for this function.
"""

import math

import taichi as ti

WENDLAND_NORM = 7.0 / (4.0 * math.pi)
"""``sigma h^2`` of the 2D Wendland C2 function."""
SUPPORT_PER_H = 2.0
"""The support radius in smoothing lengths."""


@ti.func
def w_wendland(r, h):
    """``W(r)`` (1/m^2), zero beyond ``2h``."""
    inv_h = 1.0 / h  # loop-invariant in a neighbour loop: the divisions leave the loop
    q = r * inv_h
    s = ti.max(1.0 - 0.5 * q, 0.0)  # 0 outside the support: no branch
    return WENDLAND_NORM * inv_h * inv_h * s * s * s * s * (2.0 * q + 1.0)


@ti.func
def grad_factor_wendland(r, h):
    """``F = W'(r) / r`` (1/m^4): ``grad_i W(x_ij) = F x_ij``; finite at ``r = 0``."""
    inv_h = 1.0 / h
    q = r * inv_h
    s = ti.max(1.0 - 0.5 * q, 0.0)
    inv_h2 = inv_h * inv_h
    return -5.0 * WENDLAND_NORM * inv_h2 * inv_h2 * s * s * s


@ti.func
def wendland_pair(r, h):
    """``[W(r), F(r)]`` together, sharing their powers of ``1 - q/2``."""
    inv_h = 1.0 / h
    q = r * inv_h
    s = ti.max(1.0 - 0.5 * q, 0.0)  # 0 outside the support: no branch
    s3 = s * s * s
    k = WENDLAND_NORM * inv_h * inv_h
    return ti.Vector([k * s3 * s * (2.0 * q + 1.0), -5.0 * k * inv_h * inv_h * s3])


def w_wendland_host(r: float, h: float) -> float:
    """``W(r)`` on the host (1/m^2)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    return WENDLAND_NORM / h**2 * (1.0 - 0.5 * q) ** 4 * (2.0 * q + 1.0)
