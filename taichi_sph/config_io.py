"""Reading scene files: TOML into :mod:`taichi_sph.config` dataclasses, with precise errors.

Built-in scenes live in the project's ``configs/`` folder (installed as ``taichi_sph/configs``).
``--set section.key=value`` overrides edit the raw TOML table before validation; list entries
are addressed by index or by name (``liquids.water.viscosity=5``).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import sys
import typing
from pathlib import Path
from typing import Any

import numpy as np

from .colours import MAPPED_FIELDS, colour_map_table
from .config import SMOOTHING_RATIO_RANGE, SceneConfig
from .config_convert import build
from .errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def scenes_dir() -> Path:
    """Folder of the built-in scene files."""
    here = Path(__file__).resolve().parent
    installed = here / "configs"
    return installed if installed.is_dir() else here.parent / "configs"


def builtin_scenes() -> dict[str, Path]:
    """Built-in scene names and their files."""
    return {p.stem: p for p in sorted(scenes_dir().glob("*.toml"))}


def scene_descriptions() -> list[tuple[str, str]]:
    """``(name, one-line description)`` of every built-in scene."""
    out = []
    for name, path in builtin_scenes().items():
        try:
            description = tomllib.loads(path.read_text()).get("description", "")
        except (OSError, tomllib.TOMLDecodeError):
            description = "(unreadable)"
        out.append((name, str(description).strip().splitlines()[0] if description else ""))
    return out


def resolve_scene(source: str | Path) -> Path:
    """The file of ``source``: a path to a TOML file or the name of a built-in scene."""
    path = Path(source)
    if path.suffix == ".toml" or path.exists() or "/" in str(source):
        if not path.is_file():
            raise ConfigError(str(source), "", "scene file not found")
        return path
    scenes = builtin_scenes()
    if str(source) in scenes:
        return scenes[str(source)]
    close = difflib.get_close_matches(str(source), list(scenes), n=1)
    raise ConfigError(
        str(source),
        "",
        f"no such scene file or built-in scene (built-in: {', '.join(scenes)})",
        suggestion=close[0] if close else None,
    )


def load_scene(source: str | Path, overrides: typing.Sequence[str] = ()) -> SceneConfig:
    """Read, override and validate a scene; raises :class:`ConfigError` on any problem."""
    path = resolve_scene(source)
    label = str(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(label, "", f"cannot read the file: {exc.__class__.__name__}") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(label, "", f"TOML syntax error: {exc}") from None
    for item in overrides:
        apply_override(raw, item, label)
    raw.setdefault("name", path.stem)
    return parse_scene(raw, label)


def scene_to_raw(scene: SceneConfig) -> dict:
    """``scene`` as a plain table (lists, no ``None``: an unset optional key is left out, as
    in a scene file) that :func:`parse_scene` turns back into an equal scene."""

    def plain(value):
        if isinstance(value, dict):
            return {k: plain(v) for k, v in value.items() if v is not None}
        if isinstance(value, list | tuple):
            return [plain(v) for v in value]
        return value

    return plain(dataclasses.asdict(scene))


def parse_scene(raw: dict, label: str) -> SceneConfig:
    """Build and check a :class:`SceneConfig` from a raw TOML table."""
    scene = build(SceneConfig, raw, label, "")
    check_scene(scene, label)
    return scene


def parse_value(text: str) -> Any:
    """A ``--set`` value: any TOML value (``1e-4``, ``"auto"``, ``[0, -9.81]``), else a string."""
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text


def apply_override(raw: dict, item: str, label: str) -> None:
    """Apply one ``section.key=value`` override to ``raw`` in place."""
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError("--set", item, "must look like section.key=value")
    parts = key.split(".")
    node: Any = raw
    for depth, part in enumerate(parts[:-1]):
        here = ".".join(parts[: depth + 1])
        if isinstance(node, list):
            node = _list_entry(node, part, here)
        else:
            node = node.setdefault(part, {})
        if not isinstance(node, dict | list):
            raise ConfigError("--set", here, "is not a table")
    if isinstance(node, list):
        raise ConfigError("--set", key, "names a list entry, not a key")
    node[parts[-1]] = parse_value(text.strip())


def _list_entry(entries: list, part: str, key: str) -> Any:
    if part.isdigit() and int(part) < len(entries):
        return entries[int(part)]
    for entry in entries:
        if isinstance(entry, dict) and entry.get("name") == part:
            return entry
    names = [str(e.get("name")) for e in entries if isinstance(e, dict)]
    raise ConfigError(
        "--set", key, f"no entry {part!r} (indices 0..{len(entries) - 1}, names {names})"
    )


# -- rules that span several keys ---------------------------------------------------------------


def check_scene(scene: SceneConfig, label: str) -> None:
    """Cross-key rules: ranges, shapes inside the tank, unique names, a stable ``dt``."""
    from .liquid import parse_colour
    from .scenes import liquid_groups
    from .timestep import stable_step

    lo, hi = scene.domain.lower, scene.domain.upper
    if not (hi[0] > lo[0] and hi[1] > lo[1]):
        raise ConfigError(label, "domain.upper", "must exceed domain.lower on both axes", list(hi))
    sim = scene.simulation
    ratio = sim.smoothing_length / sim.particle_spacing
    low, high = SMOOTHING_RATIO_RANGE
    if not low <= ratio <= high:
        raise ConfigError(
            label,
            "simulation.smoothing_length",
            f"must be {low:g} to {high:g} particle spacings (h / spacing = {ratio:.3g})",
            sim.smoothing_length,
        )
    if not scene.liquids:
        raise ConfigError(label, "liquids", "at least one [[liquids]] entry is required")
    names = [liq.name for liq in scene.liquids]
    for k, liquid in enumerate(scene.liquids):
        prefix = f"liquids.{k}"
        if names.count(liquid.name) > 1:
            raise ConfigError(label, f"{prefix}.name", "must be unique", liquid.name)
        try:
            parse_colour(liquid.colour)
        except ValueError:
            raise ConfigError(
                label, f"{prefix}.colour", "must be '#rrggbb'", liquid.colour
            ) from None
        if not liquid.shapes:
            raise ConfigError(label, f"{prefix}.shapes", "at least one shape is required")
        for s, shape in enumerate(liquid.shapes):
            _check_shape(column_box(shape, scene), lo, hi, label, f"{prefix}.shapes.{s}")
    for k, obstacle in enumerate(scene.obstacles):
        make_obstacle(obstacle, label, f"obstacles.{k}", lo, hi)
    if all(liquid.solid for liquid in scene.liquids):
        raise ConfigError(label, "liquids", "at least one entry must be a liquid (solid = false)")
    for key in ("background", "wall_colour", "concentration_colour"):
        try:
            parse_colour(getattr(scene.render, key))
        except ValueError:
            raise ConfigError(
                label, f"render.{key}", "must be '#rrggbb'", getattr(scene.render, key)
            ) from None
    render = scene.render
    if render.colour_by in MAPPED_FIELDS:
        try:
            colour_map_table(render.colour_map)
        except ValueError as exc:
            raise ConfigError(label, "render.colour_map", str(exc)) from None
    if render.colour_range is not None and not render.colour_range[0] < render.colour_range[1]:
        raise ConfigError(
            label,
            "render.colour_range",
            "must be [low, high] with low < high",
            list(render.colour_range),
        )
    limit = stable_step(sim.smoothing_length, liquid_groups(scene), sim.gravity)
    if sim.dt != "auto" and sim.dt > limit.dt:
        raise ConfigError(label, "simulation.dt", f"exceeds the {limit.describe()}", sim.dt)
    frame = 1.0 / scene.render.fps
    if sim.dt != "auto" and sim.dt > frame:
        raise ConfigError(
            label, "simulation.dt", f"exceeds the frame interval {frame:.4g} s", sim.dt
        )


def column_box(shape, scene: SceneConfig):
    """A shape of kind "column" as the box it stands for; other shapes unchanged."""
    if shape.kind != "column":
        return shape
    (x0, y0), col = scene.domain.lower, scene.column
    return dataclasses.replace(
        shape, kind="box", lower=(x0, y0), upper=(x0 + col.width, y0 + col.width * col.aspect)
    )


def _check_shape(shape, lo, hi, label: str, key: str) -> None:
    if shape.kind == "box":
        for name in ("lower", "upper"):
            if getattr(shape, name) is None:
                raise ConfigError(label, f"{key}.{name}", "is required for a box")
        (a, b), (c, d) = shape.lower, shape.upper
        if not (c > a and d > b):
            raise ConfigError(label, f"{key}.upper", "must exceed lower on both axes", [c, d])
        corners = ((a, b), (c, d))
    elif shape.kind == "polygon":
        corners = _check_polygon(shape.vertices, label, f"{key}.vertices")
    else:
        if shape.centre is None or shape.radius is None:
            raise ConfigError(
                label,
                f"{key}.{'centre' if shape.centre is None else 'radius'}",
                "is required for a disc",
            )
        (cx, cy), r = shape.centre, shape.radius
        corners = ((cx - r, cy - r), (cx + r, cy + r))
    for x, y in corners:
        if not (lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1]):
            raise ConfigError(label, key, f"fluid outside the domain {list(lo)}-{list(hi)}", [x, y])
    if not all(math.isfinite(v) for v in shape.velocity):
        raise ConfigError(label, f"{key}.velocity", "must be finite", list(shape.velocity))


def make_obstacle(config, label: str, key: str, lo, hi):
    """The :class:`~taichi_sph.obstacles.Obstacle` of an obstacle table, checked: enough
    points, no zero-length segment, a positive box size, everything inside the tank."""
    from .obstacles import Obstacle

    common = {"restitution": config.restitution, "friction": config.friction}
    if config.kind == "box":
        for name in ("centre", "size"):
            if getattr(config, name) is None:
                raise ConfigError(label, f"{key}.{name}", "is required for a box")
        if not (config.size[0] > 0 and config.size[1] > 0):
            raise ConfigError(label, f"{key}.size", "must be > 0 on both axes", list(config.size))
        obstacle = Obstacle.rotated_box(config.centre, config.size, config.angle, **common)
    else:
        points = config.points
        wanted = "2" if config.kind == "segment" else "at least 2"
        if points is None:
            raise ConfigError(label, f"{key}.points", f"is required for a {config.kind}")
        if len(points) < 2 or (config.kind == "segment" and len(points) != 2):
            raise ConfigError(
                label, f"{key}.points", f"needs {wanted} points", [list(p) for p in points]
            )
        if any(a == b for a, b in zip(points, points[1:], strict=False)):
            raise ConfigError(
                label,
                f"{key}.points",
                "repeats a point (a segment of no length)",
                [list(p) for p in points],
            )
        obstacle = Obstacle.polyline(points, **common)
    ends = obstacle.segments.reshape(-1, 2)
    outside = (ends < np.asarray(lo)) | (ends > np.asarray(hi))
    if outside.any():
        corner = ends[np.any(outside, axis=1)][0]
        raise ConfigError(
            label, key, f"reaches outside the domain {list(lo)}-{list(hi)}", corner.tolist()
        )
    return obstacle


def _check_polygon(vertices, label: str, key: str) -> tuple:
    """A simple polygon of at least three corners with an area; returns its corners."""
    from .geometry import polygon_area, polygon_is_simple

    if vertices is None:
        raise ConfigError(label, key, "is required for a polygon")
    if len(vertices) < 3:
        raise ConfigError(label, key, "needs at least 3 corners", [list(v) for v in vertices])
    if not polygon_is_simple(vertices):
        raise ConfigError(label, key, "must not cross itself", [list(v) for v in vertices])
    if polygon_area(vertices) == 0.0:
        raise ConfigError(label, key, "encloses no area", [list(v) for v in vertices])
    return tuple(vertices)
