"""The shear stress of a smooth wall on the liquid next to it, from the law of the wall: the
``wall_function`` wall model of delta-SPH (free-slip walls of particles for the pressure, and
this stress for the friction that a resolution of millimetres cannot resolve).

For a particle at distance ``y`` from a wall, moving along it at speed ``U``, the friction
velocity ``u*`` (the wall stress ``tau = rho u*^2``) follows from the mean velocity profile of a
turbulent boundary layer on a smooth wall (Pope 2000, *Turbulent Flows*, sections 7.1.3-7.1.4)::

    U / u* = y u* / nu                        (viscous sublayer, y+ = y u* / nu < Y_PLUS_MATCH)
    U / u* = ln(y u* / nu) / KARMAN + LOG_LAW_B   (log law, y+ >= Y_PLUS_MATCH)

``KARMAN`` and ``LOG_LAW_B`` are the law's universal constants (nothing in them is fitted to a
flow); ``Y_PLUS_MATCH`` is where the two profiles meet. Each particle within the support ``L =
2h`` of one of the tank's four walls takes the stress as the acceleration::

    a = -u*^2 w(y) U_t / |U_t|,   w(y) = 3 (1 - y / L)^2 / L,

along the wall (``U_t`` the velocity along it): ``w`` integrates to one over ``0 <= y <= L``,
so that the particles of a layer ``L`` thick or more (``sum V w`` about one per unit length of
wall) feel a force ``tau`` per unit length of wall, the stress spread over the rows that the
wall particles' pressure reaches. Each particle estimates ``u*`` from its own ``U`` and ``y``
(in a logarithmic layer every row gives the same ``u*``), ``nu = mu / rho0`` of its liquid;
``y`` is taken as at least half a particle spacing (the first row's distance), so that the
stress stays finite as a particle nears the wall. An obstacle's face (a segment of it) acts in
the same way on the particles whose foot on its line falls within it, at their distance from
its line, along it (:func:`segment_wall_shear`): on both sides of a thin platform, and never
through another segment. The law is that of a developed turbulent boundary layer in the mean:
where a flow starts from rest along a wall (a released column's first tenths of a second) the
real layer is laminar and its stress lower, and under a dam-break front, where the layer is
young and thin, it can be higher; the model sees neither. It spreads the stress over ``2h``,
far more than a real layer's first second (``sqrt(nu t)``, a millimetre): in ``dam_break`` a
film a particle or two thick lags on the left wall above the falling column at 0.3 s.
"""

import taichi as ti

from .sight import FACE_LIFT, blocked

KARMAN = 0.41
"""von Karman's constant ``kappa`` of the log law."""
LOG_LAW_B = 5.2
"""The log law's additive constant for a smooth wall."""
Y_PLUS_MATCH = 11.06
"""``y+`` where the sublayer's ``U+ = y+`` meets the log law (``y+ = ln(y+) / 0.41 + 5.2``)."""
FLOOR, LID, LEFT, RIGHT, FACES = 0, 1, 2, 3, 4
"""The tank's walls, as :func:`box_wall_shear` numbers them (across the second axis for 0 and
1, the first for 2 and 3; at the box's upper end for the odd ones), and the obstacles' faces
(:func:`segment_wall_shear`)."""
ALL_WALLS = (FLOOR, LID, LEFT, RIGHT, FACES)
NEWTON_STEPS = 6
"""Newton steps on the log law ``F(u) = u (ln(y u / nu) / KARMAN + LOG_LAW_B) - U = 0``; from
the right of the root (``F`` is convex and rising), each squares the relative error, of order
0.1 at the start."""


@ti.func
def friction_velocity(U, y, nu):
    """``u*`` (m/s) of speed ``U`` (m/s) at distance ``y`` (m) from a smooth wall in a liquid of
    kinematic viscosity ``nu`` (m^2/s): the sublayer's ``sqrt(nu U / y)`` where that gives
    ``y+`` below :data:`Y_PLUS_MATCH`, else the log law's root, from the law's ``u*`` at the
    sublayer's ``y+`` (at least the root, since ``y+`` only grows from there)."""
    u = ti.sqrt(nu * U / y)
    plus = u * y / nu
    if plus >= Y_PLUS_MATCH:
        u = U / (ti.log(plus) / KARMAN + LOG_LAW_B)
        for _ in ti.static(range(NEWTON_STEPS)):
            profile = ti.log(y * u / nu) / KARMAN + LOG_LAW_B
            u -= (u * profile - U) / (profile + 1.0 / KARMAN)
    return u


def tank_walls(walls: tuple[int, ...]) -> tuple[int, ...]:
    """The tank's walls among ``walls`` (a tuple of :data:`ALL_WALLS`' members), for
    :func:`box_wall_shear`: every one but :data:`FACES`."""
    return tuple(w for w in walls if w != FACES)


@ti.func
def box_wall_shear(x, v, lower, upper, support, nu, closest, walls: ti.template()):
    """The acceleration (2,) of a particle at ``x`` moving at ``v`` from the stress of the
    walls ``walls`` (a static tuple of :data:`FLOOR`, :data:`LID`, :data:`LEFT` and
    :data:`RIGHT`) of the box ``lower``-``upper``, within ``support`` of each; ``closest`` the
    least distance used in the law (half a spacing)."""
    out = ti.Vector.zero(float, 2)
    for wall in ti.static(walls):
        normal = 1 - wall // 2  # the axis across the wall
        along = 1 - normal
        y = x[normal] - lower[normal]
        if ti.static(wall % 2 == 1):
            y = upper[normal] - x[normal]
        speed = ti.abs(v[along])
        if y < support and speed > 0:
            out[along] -= spread_stress(speed, y, support, nu, closest) * v[along] / speed
    return out


@ti.func
def segment_wall_shear(table: ti.template(), x, v, support, nu, closest):
    """The acceleration (2,) of a particle at ``x`` moving at ``v`` from the stress of the
    obstacles' faces (the segments of the :class:`~taichi_sph.core.obstacles.ObstacleTable`
    ``table``): each face whose line is within ``support`` of ``x``, where the particle's
    foot on that line lies between the face's ends and no other segment stands between the
    two (the foot lifted off its face by ``FACE_LIFT`` of the distance, so that the face
    itself does not count), along the face."""
    out = ti.Vector.zero(float, 2)
    for k in range(table.n_segments):
        a, b, normal = table.a[k], table.b[k], table.normal[k]
        tangent = ti.Vector([normal[1], -normal[0]])  # from a to b (the table's normal's turn)
        foot_at = (x - a).dot(tangent)
        y = ti.abs((x - a).dot(normal))
        u_t = v.dot(tangent)
        if 0.0 <= foot_at <= (b - a).dot(tangent) and y < support and u_t != 0.0:
            foot = a + foot_at * tangent
            if not blocked(table, x, foot + FACE_LIFT * (x - foot), True):
                stress = spread_stress(ti.abs(u_t), y, support, nu, closest)
                out -= stress * ti.math.sign(u_t) * tangent
    return out


@ti.func
def spread_stress(speed, y, support, nu, closest):
    """``u*^2 w(y)`` (m/s^2 per unit of the spread): the law's stress at speed ``speed`` and
    distance ``y`` (at least ``closest`` in the law), spread over ``support``."""
    u = friction_velocity(speed, ti.max(y, closest), nu)
    weight = 3.0 * (1.0 - ti.max(y, 0.0) / support) ** 2 / support
    return u * u * weight
