"""Host-side set-up of the delta-SPH scheme: its options (a scene's ``[delta_sph]`` table),
the wall particles round the tank, each liquid's depth and default sound speed, the
hydrostatic initial density, the kernels' constants; and the energy of compression.

Wall particles (Adami, Hu & Adams 2012) continue the fluid's square lattice through the tank
walls: ``layers`` rows outside each wall at ``(k + 1/2) dx`` from it, corners filled, so that
a fluid particle next to a wall has a full support of neighbours. An obstacle gets rows of the
same kind behind each face, each particle with the way to the face it backs (its ``face``
vector): a box is filled to ``layers`` rows inside its faces (those not lying on a tank
wall), a segment gets ``layers`` rows on each side, each row backing the face on the other
side, so that fluid on the two sides of a thin platform each sees its own rows
(:mod:`taichi_sph.core.sight`).
"""

from __future__ import annotations

import math

import numpy as np

from ..fields import WALL
from ..obstacles import box_axes
from ..validators import Flag, Strict, choice, number
from ..wendland import w_wendland_host


class DeltaOptions(Strict):
    """The ``[delta_sph]`` table of a scene."""

    delta: number(ge=0, doc="density diffusion coefficient") = 0.1
    alpha: number(ge=0, doc="artificial viscosity coefficient") = 0.02
    sound_speed_factor: number(gt=0, doc="c0 / sqrt(g H) where a liquid gives none") = 20.0
    shifting: Flag = True
    shifting_coefficient: number(gt=0, doc="A in dr = -A h |v| dt sum (...) grad W dx^2") = 2.0
    free_surface: number(gt=0, doc="div r below which a particle is at the free surface") = 1.5
    near_surface: number(gt=0, doc="div r below which its shift follows the surface") = 1.8
    subtract_hydrostatic: Flag = False  # a tank filled to its lid only: see delta_terms
    diffusion: choice(
        "hydrostatic",
        "renormalised",
        "surface_renormalised",
        doc="psi of the density diffusion: the hydrostatic difference subtracted, the "
        "renormalised density gradients', or the first in a full support and the second in a "
        "pair either of whose supports the free surface cuts (see delta_sph)",
    ) = "surface_renormalised"
    cut_support: number(
        gt=0, doc="div r below which the free surface cuts a particle's support (2 in the bulk)"
    ) = 1.9
    shift_density: choice(
        "taylor",
        "continuity",
        doc="how a shift changes a particle's density: by the density field's slope along it "
        "(taylor), or as the particle's motion in the continuity equation, so that the "
        "volumes m / rho keep to the particles' spacing (see delta_sph)",
    ) = "taylor"


def wall_lattice(lower, upper, dx: float, layers: int) -> np.ndarray:
    """Positions (M, 2) of ``layers`` rows of wall particles round the box ``lower``-``upper``,
    on the lattice ``lower + (k + 1/2) dx`` continued through the walls (its spacing
    stretched, as a box of fluid's is, to fit the box exactly)."""
    lo, hi = np.asarray(lower, dtype=np.float64), np.asarray(upper, dtype=np.float64)
    counts = np.maximum(1, np.round((hi - lo) / dx).astype(int))
    step = (hi - lo) / counts
    axes = [lo[a] + (np.arange(-layers, counts[a] + layers) + 0.5) * step[a] for a in (0, 1)]
    gx, gy = np.meshgrid(*axes)
    points = np.stack([gx.ravel(), gy.ravel()], axis=1)
    inside = np.all((points > lo) & (points < hi), axis=1)
    return points[~inside]


def obstacle_walls(obstacles, lower, upper, dx: float, layers: int):
    """Wall particles of ``obstacles`` (module text): positions (M, 2) and face vectors (M, 2),
    from each particle to the nearest point of the face it backs (its length the particle's
    depth behind the face); only those inside the tank."""
    points, faces = [np.zeros((0, 2))], [np.zeros((0, 2))]
    for obstacle in obstacles:
        if obstacle.box is not None:
            x, face = _box_walls(obstacle.box, lower, upper, dx, layers)
        else:
            x, face = _segment_walls(obstacle.segments, dx, layers)
        points.append(x)
        faces.append(face)
    x, face = np.concatenate(points), np.concatenate(faces)
    lo, hi = np.asarray(lower, dtype=np.float64), np.asarray(upper, dtype=np.float64)
    inside = np.all((x > lo) & (x < hi), axis=1)
    return x[inside], face[inside]


def _box_walls(box, lower, upper, dx: float, layers: int):
    """A box's lattice (spacing stretched to fit it) within ``layers`` spacings of a face
    that does not lie on a tank wall, each point backing the nearest such face."""
    centre, half, angle = box
    half = np.asarray(half, dtype=np.float64)
    u, w = box_axes(angle)
    counts = np.maximum(1, np.round(2 * half / dx).astype(int))
    s = -half[0] + (np.arange(counts[0]) + 0.5) * 2 * half[0] / counts[0]
    t = -half[1] + (np.arange(counts[1]) + 0.5) * 2 * half[1] / counts[1]
    gs, gt = (a.ravel() for a in np.meshgrid(s, t))
    # the faces: right, left, top, bottom: outward normal and the distance of each point to it
    normals = np.array([u, -u, w, -w])
    depth = np.stack([half[0] - gs, half[0] + gs, half[1] - gt, half[1] + gt], axis=1)
    mids = np.asarray(centre) + normals * np.array([half[0], half[0], half[1], half[1]])[:, None]
    lo, hi = np.asarray(lower, dtype=np.float64), np.asarray(upper, dtype=np.float64)
    on_tank = np.any((mids < lo + 0.5 * dx) | (mids > hi - 0.5 * dx), axis=1)
    if on_tank.all():
        return np.zeros((0, 2)), np.zeros((0, 2))
    depth[:, on_tank] = np.inf
    nearest = np.argmin(depth, axis=1)
    d = depth[np.arange(len(gs)), nearest]
    keep = d < layers * dx
    x = np.asarray(centre) + gs[:, None] * u + gt[:, None] * w
    face = d[:, None] * normals[nearest]
    return x[keep], face[keep]


def _segment_walls(segments, dx: float, layers: int):
    """``layers`` rows at ``(k + 1/2) dx`` on each side of every segment, along it at most a
    spacing apart, each row backing the face on the other side."""
    points, faces = [], []
    for a, b in np.asarray(segments, dtype=np.float64):
        length = float(np.linalg.norm(b - a))
        along = (b - a) / length
        normal = np.array([-along[1], along[0]])
        count = max(1, round(length / dx))
        feet = a + ((np.arange(count) + 0.5) * length / count)[:, None] * along
        for k in range(layers):
            depth = (k + 0.5) * dx
            for side in (1.0, -1.0):  # the rows behind the face on the +normal side first
                points.append(feet - side * depth * normal)
                faces.append(np.tile(side * depth * normal, (count, 1)))
    return np.concatenate(points), np.concatenate(faces)


def all_walls(spec, support: float) -> tuple[np.ndarray, np.ndarray]:
    """The tank's and the obstacles' wall particles of the system ``spec`` for a support
    radius (m): positions (M, 2) and face vectors (M, 2; zero for the tank's)."""
    layers = layers_for(support, spec.spacing)
    tank = wall_lattice(spec.lower, spec.upper, spec.spacing, layers)
    x, face = obstacle_walls(spec.obstacles, spec.lower, spec.upper, spec.spacing, layers)
    return np.concatenate([tank, x]), np.concatenate([np.zeros_like(tank), face])


def layers_for(support: float, dx: float) -> int:
    """Rows of wall particles that fill a support radius (at least one)."""
    return max(1, math.ceil(support / dx - 1e-9))


def _heights(x: np.ndarray, gravity) -> tuple[np.ndarray, np.ndarray]:
    """Height along ``-g`` and position across it of every point (M,), (M,)."""
    g = np.asarray(gravity, dtype=np.float64)
    up = -g / np.linalg.norm(g)
    across = np.array([up[1], -up[0]])
    return x @ up, x @ across


def liquid_depths(x: np.ndarray, group: np.ndarray, n_groups: int, gravity, dx: float):
    """Each group's initial depth ``H`` (m): the height its particles span along gravity plus
    a spacing (NaN for a group without particles, and for all without gravity)."""
    out = np.full(n_groups, np.nan)
    if np.any(gravity):  # (no height along no direction)
        heights, _ = _heights(np.asarray(x, dtype=np.float64), gravity)
        for g in range(n_groups):
            mine = heights[np.asarray(group) == g]
            if len(mine):
                out[g] = float(mine.max() - mine.min()) + dx
    return out


def sound_speeds(spec, x: np.ndarray, group: np.ndarray, factor: float) -> np.ndarray:
    """Each liquid's ``c0``: its ``sound_speed``, or ``factor sqrt(|g| H)`` with ``H`` its
    initial depth (:func:`liquid_depths`)."""
    gravity = float(np.linalg.norm(spec.gravity))
    depths = liquid_depths(x, group, len(spec.groups), spec.gravity, spec.spacing)
    speeds = []
    for g, depth in zip(spec.groups, depths, strict=True):
        if g.sound_speed is not None:
            speeds.append(g.sound_speed)
        elif gravity > 0 and np.isfinite(depth):
            speeds.append(factor * math.sqrt(gravity * depth))
        else:
            raise ValueError(f"delta_sph: liquid {g.name!r} needs a sound_speed")
    return np.array(speeds)


def hydrostatic_density(x, group, rho0, c0, gravity, dx: float, obstacles=()) -> np.ndarray:
    """The density (M,) at which each fluid particle carries the weight above it: in each
    column one spacing wide across gravity, from the top down, ``p = sum rho0_k |g| dx`` over
    the particles above plus half its own, restarting below a gap of more than 1.5 spacings
    (a drop above a pool does not load the pool) or an obstacle (a platform carries what
    lies on it), and ``rho = rho0 + p / c0^2``."""
    x = np.asarray(x, dtype=np.float64)
    group = np.asarray(group)
    rho0 = np.asarray(rho0, dtype=np.float64)[group]
    c0 = np.asarray(c0, dtype=np.float64)[group]
    g = float(np.linalg.norm(gravity))
    if g == 0.0 or not len(x):
        return rho0.copy()
    heights, across = _heights(x, gravity)
    column = np.floor(across / dx).astype(np.int64)
    order = np.lexsort((-heights, column))  # by column, top first
    pressure = np.zeros(len(x))
    load, last_column, last_height = 0.0, None, 0.0
    above = np.roll(order, 1)  # the particle before each in that order
    parted = _parted(x[above], x[order], obstacles)
    for k, cut in zip(order, parted, strict=True):
        if column[k] != last_column or last_height - heights[k] > 1.5 * dx or cut:
            load = 0.0
        pressure[k] = load + 0.5 * rho0[k] * g * dx
        load += rho0[k] * g * dx
        last_column, last_height = column[k], heights[k]
    return rho0 + pressure / c0**2


def _parted(p: np.ndarray, q: np.ndarray, obstacles) -> np.ndarray:
    """Whether an obstacle segment crosses the line from each ``p`` to its ``q`` (M,)."""
    out = np.zeros(len(p), dtype=bool)
    for obstacle in obstacles:
        for a, b in obstacle.segments:
            out |= (_side(a, b, p) * _side(a, b, q) < 0) & (_side(p, q, a) * _side(p, q, b) < 0)
    return out


def _side(u, v, w):
    """``(v - u) x (w - u)``: positive where ``w`` lies left of the line ``u -> v``."""
    return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (
        w[..., 0] - u[..., 0]
    )


def initial_columns(spec, x, group, n: int, solute, c0, masses, faces) -> dict[str, np.ndarray]:
    """The scheme's own fields for the ``n`` particles of the groups and the walls after them:
    the hydrostatic density (of each particle's reference ``rho0 (1 + beta C)``), ``kind``
    (a solid group's particles are wall particles, their area ``phi dx^2`` the solid left),
    ``V = m / rho``, the walls' ``face`` vectors (``faces``, M rows) and ``div r`` of the
    bulk."""
    solid = spec.solid_groups[group[:n]]
    c = np.zeros(n) if solute is None else np.asarray(solute[:n], dtype=np.float64)
    beta = np.array([g.solutal_expansion for g in spec.groups])[group[:n]]
    conc = np.where(solid, 0.0, c)
    ref = np.array([g.reference_density for g in spec.groups])[group[:n]] * (1 + beta * conc)
    rho = ref.copy()
    liquid = ~solid
    rho[liquid] = hydrostatic_density(
        x[:n][liquid],
        np.arange(int(liquid.sum())),
        ref[liquid],
        np.asarray(c0)[group[:n]][liquid],
        spec.gravity,
        spec.spacing,
        spec.obstacles,
    )
    walls = len(x) - n
    kind = np.concatenate(
        [np.where(solid, WALL, 0).astype(np.int32), np.full(walls, WALL, np.int32)]
    )
    rho = np.concatenate([rho, np.full(walls, spec.groups[0].reference_density)])
    vol = np.concatenate(
        [masses[group[:n]] * (1 + beta * conc) / rho[:n], np.full(walls, spec.spacing**2)]
    )
    vol[np.flatnonzero(solid)] = c[solid] * spec.spacing**2  # a solid's phi dx^2
    face = np.zeros((len(x), 2))
    face[n:] = faces
    return {"rho": rho, "kind": kind, "vol": vol, "face": face, "div": np.full(len(x), 2.0)}


def constants(options: DeltaOptions, spec) -> dict[str, float]:
    """The scheme's ``constant_names`` for the system ``spec`` (the kernels' ``params``)."""
    o = options
    return {
        "delta": o.delta,
        "alpha": o.alpha,
        "shift_coefficient": o.shifting_coefficient,
        "inv_w_dx": 1.0 / w_wendland_host(spec.spacing, spec.h),
        "wall_volume": spec.spacing**2,
        "fs": o.free_surface,
        "near": o.near_surface,
        "cut_div": o.cut_support,
        "half_dt": 0.0,  # set by each step
        "background_density": min(g.reference_density for g in spec.groups),
        "lid": spec.upper[1],
    }


def elastic_energy(groups, speeds, rho, masses, group, conc) -> float:
    """``sum_a m_a e(rho_a)`` in float64 (J per unit depth) of particles with densities
    ``rho``, ``masses``, groups ``group`` and concentrations ``conc`` ((N,) each; ``speeds``
    per group), ``e`` the work of ``p = c0^2 (rho - rho_r)``, ``de = p / rho^2 drho``::

        e = c0^2 [ln(rho / rho_r) + rho_r / rho - 1] = c0^2 [ln(1 + s) - s / (1 + s)],

    ``s = rho / rho_r - 1``, ``rho_r = rho0 (1 + beta C)`` (about ``c0^2 s^2 / 2``, never
    negative). The momentum and continuity equations conserve kinetic plus potential plus this
    energy, but for the viscous terms, the diffusion and the shifting (and, to first order in
    ``s``, the continuity's ``m_b`` for ``rho_a V_b``)."""
    table = np.array([[g.reference_density, g.solutal_expansion] for g in groups])
    reference = table[group, 0] * (1.0 + table[group, 1] * np.asarray(conc, np.float64))
    s = np.asarray(rho, np.float64) / reference - 1.0
    c0 = np.asarray(speeds, np.float64)[group]
    return float(np.sum(np.asarray(masses, np.float64) * c0**2 * (np.log1p(s) - s / (1 + s))))
