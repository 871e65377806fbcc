"""Obstacles inside the tank: line segments, polylines and rotated boxes that particles bounce off.

Every obstacle is a set of straight segments, each with a restitution ``e`` (the fraction of
normal velocity kept at a bounce: 1 elastic, 0 fully inelastic) and a friction coefficient
``mu_f``. A particle's path over a step, from ``x - v dt`` to ``x`` (the drift just made), is
tested against every segment; at the earliest crossing, a fraction ``s`` of the way along the
path at the contact point ``c``, the particle is handled by the box walls' rule
(:mod:`taichi_sph.boundaries`) along the segment's normal ``n`` (pointing to the side it came
from): with ``t_bounce = (1 - s) dt`` the time since the crossing, ::

    v_n' = -e v_n                                     (normal velocity reversed, scaled)
    v_t' = v_t (1 - min(1, mu_f (1 + e) |v_n| / |v_t|)) (Coulomb friction on the impulse)
    x'   = c + v' t_bounce

which for the walls' single factor ``d`` (``e = d`` and the tangential velocity scaled by
``d``) is exactly their back-step ``x - (1 - d) t_bounce v`` reflected about the wall. The
friction law makes a particle at rest on a platform inclined at ``theta`` stick when
``tan theta <= mu_f (1 + e)`` and otherwise slide with ``g (sin theta - mu_f (1 + e) cos theta)``
on average. The new path from the contact to ``x'`` is tested again (a corner can be hit
twice), ``MAX_OBSTACLE_PASSES`` times; a particle still crossing stays at the contact.
Particles meet a segment at its skin, ``SKIN_GAPS * CONTACT_GAP`` smoothing lengths in front of
it on the side they come from (so the contact point lies on the path before any crossing, also
in a concave corner), and end at least ``CONTACT_GAP`` off it: a particle resting on a
platform sits inside the skin and is in contact every step, so friction holds it exactly
instead of letting it creep in micro-hops. Paths that pass within ``ENDPOINT_SLACK`` (as a
fraction of the segment's length) plus twice the skin of a segment's end count as hitting it,
so no path slips through the joint of a polyline or a box's corner; at a joint, which side a
path comes from is decided by the two segments together (:func:`earliest_crossing`). As a
last safety net a particle inside a box obstacle is moved out through the nearest face.

The obstacles act on the fluid through these collisions only (the ``reflect`` wall model).
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import taichi as ti

from .state import DIM, real_dtype

MAX_OBSTACLE_PASSES = 3
"""Collision passes per step: enough for a path that hits a corner and then the other side."""
CONTACT_GAP = 1e-3
"""Distance (in smoothing lengths) a particle keeps from an obstacle after a contact."""
SKIN_GAPS = 1.5
"""Particles bounce where they come within this many ``CONTACT_GAP`` of a segment (its skin);
a particle resting at ``CONTACT_GAP`` is inside the skin and so in contact every step."""
ENDPOINT_SLACK = 1e-4
"""Extension of every segment beyond its ends, as a fraction of its length."""


@dataclass(frozen=True)
class Obstacle:
    """A fixed obstacle: ``segments`` (K, 2, 2) in m, its ``restitution`` in [0, 1] and its
    ``friction`` coefficient (>= 0). ``box`` is ``(centre, half_size, angle)`` for a rotated
    box (a closed outline that particles cannot be inside), None for open outlines."""

    segments: np.ndarray
    restitution: float = 0.0
    friction: float = 0.0
    box: tuple | None = None

    def __post_init__(self) -> None:
        seg = np.asarray(self.segments, dtype=np.float64).reshape(-1, 2, DIM)
        if len(seg) == 0 or not np.all(np.isfinite(seg)):
            raise ValueError("an obstacle needs at least one segment with finite ends")
        if np.any(np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1) == 0):
            raise ValueError("obstacle segments must have a length")
        if not 0.0 <= self.restitution <= 1.0:
            raise ValueError(f"restitution must lie in [0, 1], got {self.restitution!r}")
        if not (math.isfinite(self.friction) and self.friction >= 0):
            raise ValueError(f"friction must be >= 0, got {self.friction!r}")
        object.__setattr__(self, "segments", seg)

    @classmethod
    def polyline(cls, points: Sequence[Sequence[float]], **kw) -> "Obstacle":
        """An open chain of segments through ``points`` (a segment is a two-point chain)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, DIM)
        if len(p) < 2:
            raise ValueError("a polyline needs at least 2 points")
        return cls(np.stack([p[:-1], p[1:]], axis=1), **kw)

    @classmethod
    def rotated_box(
        cls, centre: Sequence[float], size: Sequence[float], angle: float = 0.0, **kw
    ) -> "Obstacle":
        """A box of ``size`` (width, height) in m centred at ``centre``, turned ``angle``
        degrees anticlockwise."""
        half = 0.5 * np.asarray(size, dtype=np.float64)
        if not np.all(half > 0):
            raise ValueError(f"box size must be positive, got {list(size)}")
        corners = box_corners(centre, half, angle)
        segments = np.stack([corners, np.roll(corners, -1, axis=0)], axis=1)
        return cls(segments, box=(tuple(map(float, centre)), tuple(half), float(angle)), **kw)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Mask (M,) of points strictly inside a box obstacle (all False for open outlines)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, DIM)
        if self.box is None:
            return np.zeros(len(p), dtype=bool)
        centre, half, angle = self.box
        u, w = box_axes(angle)
        rel = p - np.asarray(centre)
        return (np.abs(rel @ u) < half[0]) & (np.abs(rel @ w) < half[1])


def box_axes(angle: float) -> tuple[np.ndarray, np.ndarray]:
    """The unit vectors along a box's width and height when turned ``angle`` degrees."""
    a = math.radians(angle)
    return np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])


def box_corners(centre, half, angle: float) -> np.ndarray:
    """Corners (4, 2) of a rotated box, anticlockwise from the lower left."""
    u, w = box_axes(angle)
    c = np.asarray(centre, dtype=np.float64)
    signs = ((-1, -1), (1, -1), (1, 1), (-1, 1))
    return np.array([c + su * half[0] * u + sw * half[1] * w for su, sw in signs])


@ti.data_oriented
class ObstacleTable:
    """The obstacles on Taichi fields: per segment its ends ``a``, ``b``, unit normal,
    restitution and friction; per box its centre, axes and half size. ``n_segments`` and
    ``n_boxes`` are fixed at construction and compiled in, so that a scene without obstacles
    runs the step without a single obstacle test."""

    def __init__(self, obstacles: Sequence[Obstacle], smoothing_length: float):
        self.obstacles = list(obstacles)
        segs = [o.segments for o in self.obstacles]
        seg = np.concatenate(segs) if segs else np.zeros((0, 2, DIM))
        coef = (
            np.concatenate(
                [np.tile([o.restitution, o.friction], (len(o.segments), 1)) for o in self.obstacles]
            )
            if self.obstacles
            else np.zeros((0, 2))
        )
        boxes = [o.box for o in self.obstacles if o.box is not None]
        self.n_segments = len(seg)
        self.n_boxes = len(boxes)
        self.gap = CONTACT_GAP * float(smoothing_length)
        self.a = ti.Vector.field(DIM, float)
        self.b = ti.Vector.field(DIM, float)
        self.normal = ti.Vector.field(DIM, float)
        self.restitution = ti.field(float)
        self.friction = ti.field(float)
        self.prev_seg = ti.field(ti.i32)
        self.next_seg = ti.field(ti.i32)
        self.box_centre = ti.Vector.field(DIM, float)
        self.box_u = ti.Vector.field(DIM, float)
        self.box_w = ti.Vector.field(DIM, float)
        self.box_half = ti.Vector.field(DIM, float)
        builder = ti.FieldsBuilder()
        builder.dense(ti.i, max(1, self.n_segments)).place(
            self.a,
            self.b,
            self.normal,
            self.restitution,
            self.friction,
            self.prev_seg,
            self.next_seg,
        )
        builder.dense(ti.i, max(1, self.n_boxes)).place(
            self.box_centre, self.box_u, self.box_w, self.box_half
        )
        self._tree = builder.finalize()
        if self.n_segments:
            d = seg[:, 1] - seg[:, 0]
            normal = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1)[:, None]
            real = real_dtype()
            self.a.from_numpy(seg[:, 0].astype(real))
            self.b.from_numpy(seg[:, 1].astype(real))
            self.normal.from_numpy(normal.astype(real))
            self.restitution.from_numpy(coef[:, 0].astype(real))
            self.friction.from_numpy(coef[:, 1].astype(real))
            prev, nxt = chain_links(self.obstacles)
            self.prev_seg.from_numpy(prev)
            self.next_seg.from_numpy(nxt)
        for k, (centre, half, angle) in enumerate(boxes):
            u, w = box_axes(angle)
            self.box_centre[k] = centre
            self.box_u[k] = u.tolist()
            self.box_w[k] = w.tolist()
            self.box_half[k] = half

    def destroy(self) -> None:
        """Free the fields."""
        self._tree.destroy()

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Mask of points inside any box obstacle."""
        inside = np.zeros(len(points), dtype=bool)
        for o in self.obstacles:
            inside |= o.contains(points)
        return inside


def chain_links(obstacles: Sequence[Obstacle]) -> tuple[np.ndarray, np.ndarray]:
    """For every segment (in table order) the segment of the same obstacle that ends where it
    starts and the one that starts where it ends, or -1 at a free end."""
    prev, nxt, first = [], [], 0
    for o in obstacles:
        seg = o.segments
        for k in range(len(seg)):
            p = next((j for j in range(len(seg)) if np.array_equal(seg[j, 1], seg[k, 0])), -1)
            q = next((j for j in range(len(seg)) if np.array_equal(seg[j, 0], seg[k, 1])), -1)
            prev.append(first + p if p >= 0 else -1)
            nxt.append(first + q if q >= 0 else -1)
        first += len(seg)
    return np.array(prev, dtype=np.int32), np.array(nxt, dtype=np.int32)


@ti.func
def _left_of(a, b, p) -> bool:
    """True when ``p`` lies to the left of the directed line ``a -> b``."""
    d = b - a
    return d[0] * (p[1] - a[1]) - d[1] * (p[0] - a[0]) > 0


@ti.func
def _left_of_joint(table: ti.template(), k1, k2, p) -> bool:
    """True when ``p`` lies in the region left of the chain segment ``k1`` then ``k2`` (which
    starts where ``k1`` ends): left of both where the chain turns left, else left of either."""
    left_1 = _left_of(table.a[k1], table.b[k1], p)
    left_2 = _left_of(table.a[k2], table.b[k2], p)
    d1 = table.b[k1] - table.a[k1]
    d2 = table.b[k2] - table.a[k2]
    inside = left_1 or left_2
    if d1[0] * d2[1] - d1[1] * d2[0] > 0:
        inside = left_1 and left_2
    return inside


@ti.func
def earliest_crossing(table: ti.template(), start, end, skip):
    """The segment that the path ``start -> end`` crosses first, the fraction ``s`` of the
    path at the crossing and the side (+1 left, -1 right of the segment) it came from:
    ``(k, s, side)`` with ``k = -1`` when it crosses none.

    A crossing of a segment's line just past an end (within ``ENDPOINT_SLACK``) where the
    chain goes on counts only if the path goes from one side of the chain's joint to the
    other, and comes from the side the joint says: so a path grazing a convex corner from
    outside neither bounces nor is thrown inside. Segment ``skip`` (the one just bounced off,
    which the path leaves or slides along) is not tested."""
    best_k = -1
    best_s = ti.cast(2.0, float)
    best_side = 1.0
    skin = SKIN_GAPS * table.gap
    for k in range(table.n_segments):
        a = table.a[k]
        n = table.normal[k]
        d0 = (start - a).dot(n)
        d1 = (end - a).dot(n)
        side = 1.0
        if d0 < 0 or (d0 == 0 and d1 < 0):
            side = -1.0
        depth0 = side * d0 - skin  # distance outside the skin, on the starting side
        depth1 = side * d1 - skin
        if k != skip and depth1 < 0 and depth1 < depth0:  # reaches the skin, or goes deeper
            s = ti.cast(0.0, float)
            if depth0 > 0:
                s = depth0 / (depth0 - depth1)
            contact = start + s * (end - start)
            ab = table.b[k] - a
            length2 = ab.dot(ab)
            u = (contact - a).dot(ab) / length2
            slack = ENDPOINT_SLACK + 2.0 * skin / ti.sqrt(length2)  # the skin's corners too
            hit = -slack <= u <= 1.0 + slack
            joint_prev = table.prev_seg[k]
            joint_next = table.next_seg[k]
            if hit and u < 0 and joint_prev >= 0:
                was_left = _left_of_joint(table, joint_prev, k, start)
                hit = was_left != _left_of_joint(table, joint_prev, k, end)
                side = 1.0 if was_left else -1.0
            elif hit and u > 1 and joint_next >= 0:
                was_left = _left_of_joint(table, k, joint_next, start)
                hit = was_left != _left_of_joint(table, k, joint_next, end)
                side = 1.0 if was_left else -1.0
            if hit and s < best_s:
                best_k = k
                best_s = s
                best_side = side
    return best_k, best_s, best_side


@ti.func
def bounce(table: ti.template(), k, side, start, end, s, v, span):
    """Contact with segment ``k``, coming from ``side``, at fraction ``s`` of the path
    ``start -> end``, which took ``span`` seconds (see the module text): returns the contact
    point, the new position and the new velocity."""
    n = side * table.normal[k]  # towards the side the particle came from
    e = table.restitution[k]
    contact = start + s * (end - start)
    v_n = v.dot(n)
    v_new = v
    if v_n < 0:  # moving in (the path's direction); nothing changes for one leaving already
        v_t = v - v_n * n
        speed_t = v_t.norm()
        if speed_t > 0:
            v_t *= 1.0 - ti.min(1.0, table.friction[k] * (1.0 + e) * -v_n / speed_t)
        v_new = v_t - e * v_n * n
    x_new = contact + v_new * (1.0 - s) * span
    x_new += ti.max(0.0, table.gap - (x_new - table.a[k]).dot(n)) * n
    return contact, x_new, v_new


@ti.func
def push_out_of_boxes(table: ti.template(), x, v):
    """A point inside a box obstacle moved out through the nearest face (its inward normal
    velocity removed)."""
    for k in range(table.n_boxes):
        rel = x - table.box_centre[k]
        cu = rel.dot(table.box_u[k])
        cw = rel.dot(table.box_w[k])
        half = table.box_half[k]
        depth_u = half[0] - ti.abs(cu)
        depth_w = half[1] - ti.abs(cw)
        if depth_u > 0 and depth_w > 0:
            axis = table.box_u[k]
            c = cu
            depth = depth_u
            if depth_w < depth_u:
                axis = table.box_w[k]
                c = cw
                depth = depth_w
            out = axis if c >= 0 else -axis
            x += (depth + table.gap) * out
            v -= ti.min(0.0, v.dot(out)) * out
    return x, v


@ti.func
def collide_obstacles_one(state: ti.template(), table: ti.template(), i, dt):
    """Swept collision of particle ``i``'s last drift with every obstacle."""
    if ti.static(table.n_segments > 0):
        x = state.x[i]
        v = state.v[i]
        start = x - v * dt
        span = dt  # the time the path start -> x takes
        last = -1  # the segment of the last bounce
        for _ in ti.static(range(MAX_OBSTACLE_PASSES)):
            k, s, side = earliest_crossing(table, start, x, last)
            if k >= 0:
                start, x, v = bounce(table, k, side, start, x, s, v, span)
                span *= 1.0 - s
                last = k
        k, _, _ = earliest_crossing(table, start, x, last)
        if k >= 0:  # still crossing after every pass: stay at the last contact
            x = start
        state.x[i] = x
        state.v[i] = v


@ti.func
def keep_out_of_boxes_one(state: ti.template(), table: ti.template(), i):
    """The safety net after the walls: particle ``i`` out of every box obstacle."""
    if ti.static(table.n_boxes > 0):
        state.x[i], state.v[i] = push_out_of_boxes(table, state.x[i], state.v[i])
