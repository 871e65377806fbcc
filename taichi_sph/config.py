"""Scene configuration: frozen dataclasses with every default, its unit and its rule.

A scene file (TOML) holds only what differs from these defaults. Unknown keys, wrong types and
broken rules raise :class:`~taichi_sph.errors.ConfigError`; :mod:`taichi_sph.config_io` reads
files, applies ``--set`` overrides and checks the rules that span several keys.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

Vec2 = tuple[float, float]


def _rule(check, rule: str, doc: str = ""):
    """Metadata for a field: ``check(value) -> bool`` must hold, else ``rule`` is reported."""
    return {"check": check, "rule": rule, "doc": doc}


def _positive(doc: str):
    return _rule(lambda v: v > 0, "must be > 0", doc)


def _non_negative(doc: str):
    return _rule(lambda v: v >= 0, "must be >= 0", doc)


@dataclass(frozen=True)
class DomainConfig:
    """The tank: an axis-aligned box whose four walls reflect particles."""

    lower: Vec2 = (0.0, 0.0)  # m, lower-left corner
    upper: Vec2 = (1.0, 1.0)  # m, upper-right corner


@dataclass(frozen=True)
class SimulationConfig:
    """Resolution, time stepping and the forces shared by every group."""

    smoothing_length: float = field(metadata=_positive("interaction radius h (m)"))
    particle_spacing: float = field(metadata=_positive("initial lattice spacing (m)"))
    dt: float | str = field(
        default="auto",
        metadata=_rule(
            lambda v: v == "auto" or (isinstance(v, float) and v > 0),
            'must be a positive number of seconds or "auto"',
            'time step (s); "auto" takes the stable limit, rounded to fit the frame interval',
        ),
    )
    duration: float = field(default=2.5, metadata=_positive("simulated time (s)"))
    gravity: Vec2 = (0.0, -9.81)  # m/s^2
    wall_restitution: float = field(
        default=0.75,
        metadata=_rule(lambda v: 0 <= v <= 1, "must lie in [0, 1]", "velocity kept at a bounce"),
    )
    precision: Literal["f32", "f64"] = "f32"  # float width of the Taichi fields
    jitter: float = field(
        default=0.0,
        metadata=_rule(
            lambda v: 0 <= v < 0.5,
            "must lie in [0, 0.5)",
            "random displacement of the initial lattice, in particle spacings",
        ),
    )
    seed: int = 0  # seed of the random jitter
    wall_model: Literal["reflect", "mirror", "mirror_no_slip"] = "reflect"
    # reflect: the method's damped reflection only; mirror: plus mirrored ghost particles with
    # free slip; mirror_no_slip: ghosts whose velocity is reversed (a no-slip wall)
    pressure_term: Literal["method", "consistent"] = "method"
    # method: the description's p_i + p_j; consistent: 2 (p_i rho_j/rho_i + p_j rho_i/rho_j)


@dataclass(frozen=True)
class ShapeConfig:
    """A region filled with a square lattice of particles: a box, a disc or a polygon.

    Shapes are filled in order (the liquids in turn, each liquid's shapes in turn) and a shape
    replaces the particles of earlier shapes inside it, so a disc of oil in a box of water
    displaces the water instead of overlapping it.
    """

    kind: Literal["box", "disc", "column", "polygon"] = "box"  # column: the [column] box
    lower: Vec2 | None = None  # m, box lower-left corner
    upper: Vec2 | None = None  # m, box upper-right corner
    centre: Vec2 | None = None  # m, disc centre
    radius: float | None = field(default=None, metadata=_positive("disc radius (m)"))
    vertices: tuple[Vec2, ...] | None = None  # m, polygon corners in order (either sense)
    velocity: Vec2 = (0.0, 0.0)  # m/s, initial velocity of the shape's particles


@dataclass(frozen=True)
class LiquidConfig:
    """One liquid group and the shapes its particles start in."""

    name: str = "water"
    reference_density: float = field(default=1000.0, metadata=_positive("rho_0 (kg/m^2)"))
    bulk_modulus: float = field(default=2000.0, metadata=_positive("k (m^2/s^2), c = sqrt(k)"))
    viscosity: float = field(default=20.0, metadata=_non_negative("mu (kg/s)"))
    numerical_viscosity: float = field(
        default=0.0, metadata=_non_negative("alpha: adds alpha rho_0 c h / 8 to mu")
    )
    particle_mass: float | None = field(
        default=None, metadata=_positive("kg; absent: least-squares fit to rho_0")
    )
    colour: str = "#2f7fd8"  # "#rrggbb"
    shapes: tuple[ShapeConfig, ...] = ()
    # solutes (taichi_sph.solutes)
    diffusivity: float = field(default=0.0, metadata=_non_negative("solute D (m^2/s)"))
    solutal_expansion: float = 0.0  # beta: rho_0 (1 + beta C); about 0.7 for salt water
    concentration: float = field(
        default=0.0,
        metadata=_rule(lambda v: 0 <= v <= 1, "must lie in [0, 1]", "initial C (kg/kg)"),
    )
    solid: bool = False  # fixed particles of solute that dissolve into the liquids
    saturation: float = field(
        default=0.26,
        metadata=_rule(lambda v: 0 < v <= 1, "must lie in (0, 1]", "a solid's C_sat (kg/kg)"),
    )
    dissolution_rate: float = field(
        default=0.0, metadata=_non_negative("a solid's dissolution rate k (m^2/s)")
    )


@dataclass(frozen=True)
class ObstacleConfig:
    """A fixed obstacle inside the tank (see :mod:`taichi_sph.obstacles`): a segment or an open
    polyline through ``points``, or a box of ``size`` at ``centre`` turned ``angle`` degrees
    anticlockwise."""

    kind: Literal["segment", "polyline", "box"] = "segment"
    points: tuple[Vec2, ...] | None = None  # m: two for a segment, two or more for a polyline
    centre: Vec2 | None = None  # m, box centre
    size: Vec2 | None = None  # m, box width and height before turning
    angle: float = 0.0  # degrees, anticlockwise
    restitution: float = field(
        default=0.0,
        metadata=_rule(
            lambda v: 0 <= v <= 1, "must lie in [0, 1]", "normal velocity kept at a bounce"
        ),
    )
    friction: float = field(default=0.0, metadata=_non_negative("Coulomb friction coefficient"))


@dataclass(frozen=True)
class RenderConfig:
    """The off-screen renderer and the video writer."""

    width: int = field(
        default=1280,
        metadata=_rule(lambda v: v >= 16 and v % 2 == 0, "must be even and >= 16", "pixels"),
    )
    height: int = field(
        default=720,
        metadata=_rule(lambda v: v >= 16 and v % 2 == 0, "must be even and >= 16", "pixels"),
    )
    fps: int = field(default=30, metadata=_positive("frames per second of simulated time"))
    speed_scale: float = field(default=5.0, metadata=_positive("m/s shaded fully light"))
    particle_scale: float = field(default=1.3, metadata=_positive("disc diameter / spacing"))
    background: str = "#0b1320"  # "#rrggbb"
    wall_colour: str = "#c9d1d9"  # "#rrggbb"
    # liquid: each liquid's colour, lighter with speed; concentration: from the liquid's colour
    # to concentration_colour at C = concentration_scale; speed, density, pressure,
    # concentration_map: that field through colour_map over colour_range
    colour_by: Literal[
        "liquid", "concentration", "speed", "density", "pressure", "concentration_map"
    ] = "liquid"
    colour_map: str = "viridis"  # a colour map's name (matplotlib's registry)
    colour_range: Vec2 | None = None  # [low, high] of the field; None: from the scene
    concentration_colour: str = "#f2f2f2"  # "#rrggbb"
    concentration_scale: float = field(
        default=0.26, metadata=_positive("C drawn in the full concentration colour")
    )
    quality: int = field(
        default=23,
        metadata=_rule(
            lambda v: 0 <= v <= 51,
            "must lie in 0..51",
            "H.264 constant rate factor (lower: better)",
        ),
    )


@dataclass(frozen=True)
class OutputConfig:
    """What a run writes besides its configuration and manifest."""

    format: Literal["mp4", "gif", "png", "none"] = "mp4"  # video; png: a folder of frames
    snapshot_every: int = field(
        default=0, metadata=_non_negative("frames between particle snapshots (0: none)")
    )
    snapshot_formats: tuple[Literal["npz", "vtp"], ...] = ("npz", "vtp")
    checkpoint_every: int = field(
        default=30, metadata=_non_negative("frames between checkpoints (0: only at the end)")
    )


@dataclass(frozen=True)
class ColumnConfig:
    """A liquid column standing in the tank's lower-left corner (shapes of kind "column")."""

    width: float = field(default=0.1, metadata=_positive("column width a (m)"))
    aspect: float = field(default=2.0, metadata=_positive("height / width, n^2"))


@dataclass(frozen=True)
class SceneConfig:
    """A whole scene: the tank, the numerics, the liquids and how to draw them."""

    description: str = ""
    domain: DomainConfig = DomainConfig()
    simulation: SimulationConfig = field(default=None)  # required table
    liquids: tuple[LiquidConfig, ...] = ()
    obstacles: tuple[ObstacleConfig, ...] = ()
    column: ColumnConfig = ColumnConfig()
    render: RenderConfig = RenderConfig()
    output: OutputConfig = OutputConfig()
    name: str = ""  # set from the file name


SMOOTHING_RATIO_RANGE = (1.0, 4.0)
"""Allowed ``h / particle_spacing``: below 1 a particle has no neighbours, above 4 the cost
explodes without improving the method's low-order smoothing functions."""


def is_finite_number(value: object) -> bool:
    """True for an int or float (not bool) that is finite."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
