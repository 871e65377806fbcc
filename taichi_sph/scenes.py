"""From a :class:`~taichi_sph.config.SceneConfig` to a ready :class:`ParticleSystem`, its
stepping, its number of frames and its renderer."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .colours import default_range
from .config import SceneConfig, ShapeConfig
from .config_io import column_box, make_obstacle
from .geometry import inside_polygon
from .liquid import LiquidGroup
from .render import Renderer
from .system import ParticleSystem


def lattice(shape: ShapeConfig, spacing: float, origin=(0.0, 0.0)) -> np.ndarray:
    """Square-lattice points (M, 2) filling ``shape``.

    A box is filled a half spacing in from its edges (the spacing stretched to fit it exactly).
    Discs and polygons keep the points of the scene-wide lattice ``origin + (k + 1/2) spacing``
    that lie inside them, so that they fit without gaps against boxes whose edges lie on
    whole spacings from ``origin`` (the domain's lower corner).
    """
    if shape.kind == "box":
        (x0, y0), (x1, y1) = shape.lower, shape.upper
        nx = max(1, int(round((x1 - x0) / spacing)))
        ny = max(1, int(round((y1 - y0) / spacing)))
        xs = x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx
        ys = y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny
        gx, gy = np.meshgrid(xs, ys)
        return np.stack([gx.ravel(), gy.ravel()], axis=1)
    if shape.kind == "disc":
        (cx, cy), r = shape.centre, shape.radius
        bounds = np.array([[cx - r, cy - r], [cx + r, cy + r]])
    else:
        bounds = np.array([np.min(shape.vertices, axis=0), np.max(shape.vertices, axis=0)])
    o = np.asarray(origin, dtype=np.float64)
    first = np.floor((bounds[0] - o) / spacing - 0.5).astype(int)
    last = np.ceil((bounds[1] - o) / spacing - 0.5).astype(int)
    xs = o[0] + (np.arange(first[0], last[0] + 1) + 0.5) * spacing
    ys = o[1] + (np.arange(first[1], last[1] + 1) + 0.5) * spacing
    gx, gy = np.meshgrid(xs, ys)
    points = np.stack([gx.ravel(), gy.ravel()], axis=1)
    return points[contains(shape, points)]


def contains(shape: ShapeConfig, points: np.ndarray) -> np.ndarray:
    """Mask (M,) of ``points`` (M, 2) inside ``shape`` (a box includes its lower edges)."""
    if shape.kind == "box":
        lo, hi = np.asarray(shape.lower), np.asarray(shape.upper)
        return np.all((points >= lo) & (points < hi), axis=1)
    if shape.kind == "disc":
        c = np.asarray(shape.centre)
        return np.hypot(*(points - c).T) < shape.radius
    return inside_polygon(points, shape.vertices)


def liquid_groups(scene: SceneConfig) -> list[LiquidGroup]:
    """The scene's liquids as :class:`LiquidGroup` objects."""
    return [
        LiquidGroup(
            name=liq.name,
            reference_density=liq.reference_density,
            bulk_modulus=liq.bulk_modulus,
            viscosity=liq.viscosity,
            particle_mass=liq.particle_mass,
            colour=liq.colour,
            numerical_viscosity=liq.numerical_viscosity,
            diffusivity=liq.diffusivity,
            solutal_expansion=liq.solutal_expansion,
            concentration=liq.concentration,
            solid=liq.solid,
            saturation=liq.saturation,
            dissolution_rate=liq.dissolution_rate,
        )
        for liq in scene.liquids
    ]


def build_system(scene: SceneConfig) -> ParticleSystem:
    """A :class:`ParticleSystem` holding every liquid's shapes, jittered as configured."""
    sim = scene.simulation
    groups = liquid_groups(scene)
    system = ParticleSystem(
        domain=(scene.domain.lower, scene.domain.upper),
        smoothing_length=sim.smoothing_length,
        gravity=sim.gravity,
        groups=groups,
        wall_restitution=sim.wall_restitution,
        wall_model=sim.wall_model,
        pressure_term=sim.pressure_term,
        obstacles=scene_obstacles(scene),
    )
    rng = np.random.default_rng(sim.seed)
    lo, hi = np.array(scene.domain.lower), np.array(scene.domain.upper)
    filled: list[list] = []  # [group, positions, velocities] per shape, in order
    for group, liquid in zip(groups, scene.liquids, strict=True):
        for shape in liquid.shapes:
            box = column_box(shape, scene)
            x = lattice(box, sim.particle_spacing, scene.domain.lower)
            for entry in filled:  # the new shape displaces earlier ones
                keep = ~contains(box, entry[1])
                entry[1], entry[2] = entry[1][keep], entry[2][keep]
            v = np.broadcast_to(np.array(shape.velocity, dtype=np.float64), x.shape)
            filled.append([group, x, v])
    for group, x, v in filled:
        if sim.jitter > 0:
            x = x + rng.uniform(-sim.jitter, sim.jitter, x.shape) * sim.particle_spacing
            x = np.clip(x, lo, hi)
        for obstacle in system.obstacles:  # box obstacles displace the fluid
            free = ~obstacle.contains(x)
            x, v = x[free], v[free]
        if len(x):
            system.add_particles(group, x, v)
    return system


def scene_obstacles(scene: SceneConfig) -> list:
    """The scene's obstacles as :class:`~taichi_sph.obstacles.Obstacle` objects."""
    lo, hi = scene.domain.lower, scene.domain.upper
    return [
        make_obstacle(o, scene.name, f"obstacles.{k}", lo, hi)
        for k, o in enumerate(scene.obstacles)
    ]


@dataclass(frozen=True)
class Stepping:
    """The time step (s) and the whole number of steps between two video frames."""

    dt: float
    steps_per_frame: int


def choose_stepping(scene: SceneConfig, system: ParticleSystem) -> Stepping:
    """``dt = "auto"``: the largest step within the stable limit that divides the frame
    interval; an explicit ``dt`` is kept and the frame interval rounded to whole steps."""
    frame = 1.0 / scene.render.fps
    dt = scene.simulation.dt
    if dt == "auto":
        steps = max(1, math.ceil(frame / system.stable_step().dt - 1e-9))
        return Stepping(frame / steps, steps)
    return Stepping(float(dt), max(1, round(frame / float(dt))))


def frame_count(scene: SceneConfig, frames: int | None) -> int:
    """Frames in the video: ``frames`` if given, else one per ``1/fps`` up to the duration."""
    if frames is not None:
        return int(frames)
    return int(round(scene.simulation.duration * scene.render.fps)) + 1


def make_renderer(scene: SceneConfig, system: ParticleSystem) -> Renderer:
    """The scene's renderer."""
    r = scene.render
    return Renderer(
        width=r.width,
        height=r.height,
        lower=scene.domain.lower,
        upper=scene.domain.upper,
        palette=[g.rgb for g in system.groups],
        disc_diameter=r.particle_scale * scene.simulation.particle_spacing,
        speed_scale=r.speed_scale,
        background=r.background,
        wall_colour=r.wall_colour,
        obstacles=system.obstacles,
        colour_by=r.colour_by,
        concentration_colour=r.concentration_colour,
        concentration_scale=r.concentration_scale,
        colour_map=r.colour_map,
        colour_range=r.colour_range or scene_colour_range(scene),
    )


def scene_colour_range(scene: SceneConfig) -> tuple[float, float]:
    """The default range of the field the scene is coloured by (:func:`default_range`)."""
    liquids = [liq for liq in scene.liquids if not liq.solid]
    return default_range(
        scene.render.colour_by,
        rho0=max(liq.reference_density for liq in liquids),
        gravity=math.hypot(*scene.simulation.gravity),
        depth=scene.domain.upper[1] - scene.domain.lower[1],
        speed=scene.render.speed_scale,
        concentration=scene.render.concentration_scale,
    )
