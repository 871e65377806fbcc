"""From a :class:`~taichi_sph.config.SceneConfig` to a ready :class:`ParticleSystem`."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import SceneConfig, ShapeConfig
from .config_io import column_box
from .liquid import LiquidGroup
from .system import ParticleSystem


def lattice(shape: ShapeConfig, spacing: float) -> np.ndarray:
    """Square-lattice points (M, 2) filling ``shape``, a half spacing in from a box's edges.

    A disc's lattice is centred on the disc, keeping the points with ``|x - c| < r``.
    """
    if shape.kind == "box":
        (x0, y0), (x1, y1) = shape.lower, shape.upper
        nx = max(1, int(round((x1 - x0) / spacing)))
        ny = max(1, int(round((y1 - y0) / spacing)))
        xs = x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx
        ys = y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny
    else:
        (cx, cy), r = shape.centre, shape.radius
        k = int(math.ceil(r / spacing))
        xs = cx + np.arange(-k, k + 1) * spacing
        ys = cy + np.arange(-k, k + 1) * spacing
    gx, gy = np.meshgrid(xs, ys)
    points = np.stack([gx.ravel(), gy.ravel()], axis=1)
    if shape.kind == "disc":
        points = points[np.hypot(points[:, 0] - cx, points[:, 1] - cy) < r]
    return points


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
    )
    rng = np.random.default_rng(sim.seed)
    lo, hi = np.array(scene.domain.lower), np.array(scene.domain.upper)
    for group, liquid in zip(groups, scene.liquids, strict=True):
        for shape in liquid.shapes:
            x = lattice(column_box(shape, scene), sim.particle_spacing)
            if sim.jitter > 0:
                x = x + rng.uniform(-sim.jitter, sim.jitter, x.shape) * sim.particle_spacing
                x = np.clip(x, lo, hi)
            v = np.broadcast_to(np.array(shape.velocity, dtype=np.float64), x.shape)
            system.add_particles(group, x, v)
    return system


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
