"""One run of a scene: step, render, encode, watch for blow-ups, and record what happened.

Beside the video ``<scene>.mp4`` the run writes ``config.json`` (the resolved scene) before the
first step, and ``preview.png`` (a strip of six frames) and ``manifest.json`` (versions, arch,
counts, timings, why it stopped) at the end,
whatever ends it: completion, an unstable state, Ctrl-C or SIGTERM.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
import platform
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path

import imageio
import numpy as np
import taichi as ti

from . import __version__, runtime
from .colours import default_range
from .config import SceneConfig
from .layering import Layering, layering
from .progress import Progress
from .render import Renderer
from .scenes import Stepping, build_system, choose_stepping
from .system import ParticleSystem
from .video import PreviewStrip, VideoWriter

COMPLETED, UNSTABLE, INTERRUPTED = "completed", "unstable", "interrupted"


@dataclass
class RunReport:
    """What a run did; ``status`` is completed, unstable or interrupted."""

    status: str = COMPLETED
    reason: str = "reached the requested number of frames"
    frames: int = 0
    steps: int = 0
    simulated_time: float = 0.0
    wall_time: float = 0.0
    timings: dict = field(
        default_factory=lambda: {"setup": 0.0, "simulate": 0.0, "render": 0.0, "encode": 0.0}
    )
    video: Path | None = None
    manifest: Path | None = None
    preview: Path | None = None
    layering: Layering | None = None  # with several liquids: how they layered at the end
    solute: dict | None = None  # with solutes: the solute budget (see solute_budget)


class _TerminatedError(Exception):
    pass


def _on_sigterm(signum, frame):
    raise _TerminatedError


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


def run_scene(
    scene: SceneConfig, out_dir: Path, *, frames: int | None = None, quiet: bool = False
) -> RunReport:
    """Run ``scene`` into ``out_dir`` and return the :class:`RunReport`."""
    out_dir.mkdir(parents=True, exist_ok=True)
    report = RunReport(video=out_dir / f"{scene.name}.mp4", manifest=out_dir / "manifest.json")
    started = datetime.datetime.now(datetime.timezone.utc)
    wall0 = time.perf_counter()
    system = build_system(scene)
    stepping = choose_stepping(scene, system)
    n_frames = frame_count(scene, frames)
    write_config(scene, system, stepping, out_dir / "config.json")
    renderer = make_renderer(scene, system)
    if not quiet:
        rt = runtime.current()
        print(
            f"taichi_sph {__version__}: {scene.name} on {rt.arch} ({rt.precision}), "
            f"{system.n_particles} particles, dt = {stepping.dt:.3g} s, "
            f"{(n_frames - 1) * stepping.steps_per_frame} steps, {n_frames} frames",
            flush=True,
        )
    solute_start = system.total_solute() if system.solutes else None
    bar = Progress(n_frames, scene.name, enabled=not quiet)
    preview = PreviewStrip(out_dir / "preview.png", n_frames)
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    clock = time.perf_counter()
    report.timings["setup"] = clock - wall0
    try:
        with VideoWriter(report.video, scene.render.fps, scene.render.quality) as video:
            for k in range(n_frames):
                if k > 0:
                    for _ in range(stepping.steps_per_frame):
                        system.step(stepping.dt)
                    report.steps += stepping.steps_per_frame
                    report.simulated_time = report.steps * stepping.dt
                    problem = system.instability(report.simulated_time)
                    clock = _lap(report, "simulate", clock)
                    if problem:
                        report.status, report.reason = UNSTABLE, problem
                        break
                image = renderer.render(system.state, system.n_particles)
                clock = _lap(report, "render", clock)
                video.append(image)
                preview.offer(k, image)
                report.frames += 1
                clock = _lap(report, "encode", clock)
                bar.update(k + 1, f"t={report.simulated_time:.2f}s")
    except (KeyboardInterrupt, _TerminatedError) as exc:
        report.status = INTERRUPTED
        report.reason = (
            "interrupted by Ctrl-C"
            if isinstance(exc, KeyboardInterrupt)
            else ("terminated by SIGTERM")
        )
    finally:
        signal.signal(signal.SIGTERM, previous)
        bar.finish()
        report.preview = preview.save()
        report.layering = final_layering(scene, system)
        if solute_start is not None and not system.non_finite_count():
            report.solute = solute_budget(system, solute_start)
        report.wall_time = time.perf_counter() - wall0
        write_manifest(report, scene, system, stepping, started, report.manifest)
    return report


def solute_budget(system: ParticleSystem, start: float) -> dict:
    """Total solute (kg per unit depth) at the start and now, its relative change, and the
    fraction of the solids' solute still solid."""
    now = system.total_solute()
    solid = system.solid_mask()
    masses = system.particle_masses[system.group_ids()]
    held = float(np.sum(masses[solid] * system.solid_fractions()[solid]))
    initial_solid = float(np.sum(masses[solid]))
    return {
        "initial": start,
        "final": now,
        "relative_change": (now - start) / start if start else 0.0,
        "solid_left": held / initial_solid if initial_solid else None,
        "max_concentration": float(system.concentrations()[~solid].max()),
    }


def final_layering(scene: SceneConfig, system: ParticleSystem) -> Layering | None:
    """:func:`~taichi_sph.layering.layering` of the liquids (solid groups left out) of a
    system of several liquids, else None."""
    liquids = [k for k, g in enumerate(system.groups) if not g.solid]
    if len(liquids) < 2 or system.non_finite_count():
        return None
    groups = system.group_ids()
    keep = np.isin(groups, liquids)
    return layering(
        system.positions()[keep],
        groups[keep],
        [g.name for g in system.groups],
        [g.reference_density for g in system.groups],
        scene.simulation.particle_spacing,
    )


def _lap(report: RunReport, phase: str, since: float) -> float:
    ti.sync()
    now = time.perf_counter()
    report.timings[phase] += now - since
    return now


def write_config(
    scene: SceneConfig, system: ParticleSystem, stepping: Stepping, path: Path
) -> None:
    """The resolved scene with the derived quantities (masses, step) as JSON."""
    resolved = dataclasses.asdict(scene)
    resolved["derived"] = {
        "particles": system.n_particles,
        "particle_masses": dict(
            zip([g.name for g in system.groups], system.particle_masses.tolist(), strict=True)
        ),
        "dt": stepping.dt,
        "steps_per_frame": stepping.steps_per_frame,
        "stable_step": dataclasses.asdict(system.stable_step()),
        "sound_speed": max(g.sound_speed for g in system.groups),
    }
    _write_json(path, resolved)


def write_manifest(
    report: RunReport,
    scene: SceneConfig,
    system: ParticleSystem,
    stepping: Stepping,
    started,
    path: Path,
) -> None:
    """What ran, where, how fast, and why it stopped."""
    rt = runtime.current()
    n = system.n_particles
    sim_time = report.timings["simulate"]
    manifest = {
        "scene": scene.name,
        "status": report.status,
        "reason": report.reason,
        "video": report.video.name if report.video else None,
        "preview": report.preview.name if report.preview else None,
        "frames": report.frames,
        "fps": scene.render.fps,
        "particles": n,
        "steps": report.steps,
        "dt": stepping.dt,
        "simulated_time": report.simulated_time,
        "wall_time": report.wall_time,
        "timings": report.timings,
        "particle_steps_per_second": n * report.steps / sim_time if sim_time > 0 else None,
        "arch": rt.arch,
        "requested_arch": rt.requested_arch,
        "precision": rt.precision,
        "seed": scene.simulation.seed,
        "layering": report.layering.as_dict() if report.layering else None,
        "solute": report.solute,
        "started": started.isoformat(timespec="seconds"),
        "versions": {
            "taichi_sph": __version__,
            "taichi": ".".join(str(p) for p in ti.__version__),
            "numpy": np.__version__,
            "imageio": imageio.__version__,
            "python": platform.python_version(),
            "platform": platform.platform(),
        },
    }
    _write_json(path, manifest)


def _plain(obj):
    """JSON-ready copy: paths as text, tuples as lists, non-finite floats as null."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _write_json(path: Path, data: dict) -> None:
    """Write ``data`` atomically (temporary file, then rename)."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(_plain(data), indent=2) + "\n")
    tmp.replace(path)
