"""From a :class:`~taichi_sph.scene.schema.SceneConfig` to a ready
:class:`~taichi_sph.ParticleSystem`, its stepping and its number of frames."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.liquid import LiquidGroup
from ..core.system import ParticleSystem
from .schema import SceneConfig, scheme_options, smoothing_length
from .shapes import column_box, contains, lattice, scene_obstacles


def liquid_groups(scene: SceneConfig) -> list[LiquidGroup]:
    """The scene's liquids as :class:`~taichi_sph.LiquidGroup` objects."""
    return [liq.group() for liq in scene.liquids]


def build_system(scene: SceneConfig) -> ParticleSystem:
    """A :class:`ParticleSystem` holding every liquid's shapes, jittered as configured."""
    sim = scene.simulation
    obstacles = scene_obstacles(scene)
    system = ParticleSystem(
        domain=(scene.domain.lower, scene.domain.upper),
        smoothing_length=smoothing_length(scene),
        gravity=sim.gravity,
        groups=liquid_groups(scene),
        wall_restitution=sim.wall_restitution,
        wall_model=sim.wall_model,
        obstacles=obstacles,
        scheme=sim.scheme,
        options=scheme_options(scene),
        particle_spacing=sim.particle_spacing,
    )
    for group, x, v in scene_particles(scene, obstacles):
        system.add_particles(group, x, v)
    return system


def scene_particles(scene: SceneConfig, obstacles) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """``(group index, positions (M, 2), velocities (M, 2))`` of every non-empty shape, in
    order: each shape on the scene's lattice, displacing the earlier shapes' particles inside
    it, jittered as configured, and without the particles inside box ``obstacles``."""
    sim = scene.simulation
    rng = np.random.default_rng(sim.seed)
    lo, hi = np.array(scene.domain.lower), np.array(scene.domain.upper)
    filled: list[list] = []  # [group, positions, velocities, key] per shape, in order
    for group, liquid in enumerate(scene.liquids):
        for k, shape in enumerate(liquid.shapes):
            box = column_box(shape, scene)
            x = lattice(box, sim.particle_spacing, scene.domain.lower)
            for entry in filled:  # the new shape displaces earlier ones
                keep = ~contains(box, entry[1])
                entry[1], entry[2] = entry[1][keep], entry[2][keep]
            v = np.broadcast_to(np.array(shape.velocity, dtype=np.float64), x.shape)
            filled.append([group, x, v, f"liquids.{group}.shapes.{k}"])
    out = []
    for group, x, v, key in filled:
        if sim.jitter > 0:
            x = x + rng.uniform(-sim.jitter, sim.jitter, x.shape) * sim.particle_spacing
            x = np.clip(x, lo, hi)
        for obstacle in obstacles:  # box obstacles displace the fluid
            free = ~obstacle.contains(x)
            x, v = x[free], v[free]
        if not len(x):
            raise EmptyShapeError(
                key,
                f"holds no particle (smaller than the spacing {sim.particle_spacing:g} m, or "
                "displaced by the shapes after it or by obstacles)",
            )
        out.append((group, x, v))
    return out


class EmptyShapeError(ValueError):
    """A liquid's shape left without particles; ``key`` is its place in the scene."""

    def __init__(self, key: str, rule: str):
        super().__init__(f"{key}: {rule}")
        self.key, self.rule = key, rule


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
    return Stepping(float(dt), _whole_steps(frame, float(dt)))


def frame_interval(scene: SceneConfig) -> float:
    """Seconds between two video frames as :func:`choose_stepping` will make them, known
    without building the system: ``1 / fps``, or whole steps of an explicit ``dt``."""
    frame = 1.0 / scene.render.fps
    dt = scene.simulation.dt
    return frame if dt == "auto" else float(dt) * _whole_steps(frame, float(dt))


def _whole_steps(frame: float, dt: float) -> int:
    return max(1, round(frame / dt))


def frame_count(scene: SceneConfig, frames: int | None) -> int:
    """Frames in the video: ``frames`` if given (a whole number >= 1, else ``ValueError``),
    else one per ``1/fps`` up to the duration."""
    if frames is not None:
        if isinstance(frames, bool) or int(frames) != frames or frames < 1:
            raise ValueError(f"frames must be a whole number of at least 1 (got {frames!r})")
        return int(frames)
    return int(round(scene.simulation.duration * scene.render.fps)) + 1


def at_resolution(scene: SceneConfig, length: float, particles_across: int) -> SceneConfig:
    """``scene`` with ``particles_across`` spacings over ``length`` (m), keeping its
    ``h / spacing``."""
    sim = scene.simulation
    ratio = smoothing_length(scene) / sim.particle_spacing
    spacing = length / particles_across
    update = {"particle_spacing": spacing, "smoothing_length": ratio * spacing}
    return scene.model_copy(update={"simulation": sim.model_copy(update=update)})


def with_simulation(scene: SceneConfig, **changes) -> SceneConfig:
    """``scene`` with ``changes`` to its ``[simulation]`` table (unchecked: for values taken
    from a checked scene, such as another wall model)."""
    return scene.model_copy(update={"simulation": scene.simulation.model_copy(update=changes)})
