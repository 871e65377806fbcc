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

from . import __version__, checkpoint, runtime
from .checkpoint import CHECKPOINT_NAME, Checkpoint, Progress
from .colours import default_range
from .config import SceneConfig
from .config_io import scene_to_raw
from .layering import Layering, layering
from .progress import Progress as ProgressBar
from .render import Renderer
from .scenes import Stepping, build_system, choose_stepping
from .sinks import open_sink
from .snapshots import Snapshots, atomic_write, particle_fields, write_npz
from .system import ParticleSystem
from .video import PreviewStrip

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
        default_factory=lambda: dict.fromkeys(
            ("setup", "simulate", "render", "encode", "snapshots", "checkpoint"), 0.0
        )
    )
    video: Path | None = None  # the MP4 or GIF, or the folder of PNG frames
    manifest: Path | None = None
    preview: Path | None = None
    snapshots: int = 0
    checkpoint_frame: int | None = None  # frames covered by the last checkpoint written
    resumed_at: int | None = None  # the frame a resumed run continued from
    layering: Layering | None = None  # with several liquids: how they layered at the end
    solute: dict | None = None  # with solutes: the solute budget (see solute_budget)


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
    scene: SceneConfig,
    out_dir: Path,
    *,
    frames: int | None = None,
    quiet: bool = False,
    resume: Checkpoint | None = None,
    on_frame=None,
) -> RunReport:
    """Run ``scene`` into ``out_dir`` and return the :class:`RunReport`; with ``resume``
    continue from that checkpoint and append to the outputs already there. ``on_frame(k,
    system)`` is called after each frame is written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    report = RunReport(manifest=out_dir / "manifest.json")
    started = datetime.datetime.now(datetime.timezone.utc)
    wall0 = time.perf_counter()
    system = build_system(scene)
    if resume is None:
        stepping = choose_stepping(scene, system)
        progress = Progress(0, 0, stepping.dt, stepping.steps_per_frame, 0)
        progress.n_frames = frame_count(scene, frames)
        write_config(scene, system, stepping, out_dir / "config.json")
        outputs: dict = {"solute_start": system.total_solute() if system.solutes else None}
    else:
        system.restore(resume.state)
        progress = resume.progress
        stepping = Stepping(progress.dt, progress.steps_per_frame)
        if frames is not None or scene_to_raw(scene) != resume.scene_raw:
            progress.n_frames = max(progress.frame, frame_count(scene, frames))
        outputs = progress.outputs
        report.steps = progress.steps
        report.frames = progress.frame
        report.resumed_at = progress.frame
        for phase, seconds in outputs.get("timings", {}).items():
            report.timings[phase] += seconds
    n_frames = progress.n_frames
    out = scene.output
    sink = open_sink(
        out.format,
        out_dir,
        scene.name,
        scene.render.fps,
        scene.render.quality,
        resume=outputs.get("sink"),
    )
    snapshots = Snapshots(
        out_dir, out.snapshot_every, out.snapshot_formats, taken=outputs.get("snapshots", ())
    )
    snapshots.forget_after(progress.frame - 1)
    renderer = make_renderer(scene, system) if sink.renders else None
    preview = PreviewStrip(out_dir / "preview.png", n_frames)
    if resume is not None:
        preview.thumbs = list(resume.thumbs)
    checkpoint_path = out_dir / CHECKPOINT_NAME
    if not quiet:
        rt = runtime.current()
        again = f", resumed at frame {progress.frame}" if resume is not None else ""
        print(
            f"taichi_sph {__version__}: {scene.name} on {rt.arch} ({rt.precision}), "
            f"{system.n_particles} particles, dt = {stepping.dt:.3g} s, "
            f"{(n_frames - 1) * stepping.steps_per_frame} steps, {n_frames} frames{again}",
            flush=True,
        )
    bar = ProgressBar(n_frames, scene.name, enabled=not quiet)
    stop = _StopRequest()
    prior_wall = outputs.get("wall_time", 0.0)
    into_frame = outputs.get("steps_into_frame", 0)

    def save_checkpoint() -> None:
        outputs.update(
            sink=sink.checkpoint(),
            snapshots=snapshots.as_list(),
            timings=dict(report.timings),
            steps_into_frame=into_frame,
            wall_time=prior_wall + time.perf_counter() - wall0,
        )
        progress.frame, progress.steps, progress.outputs = report.frames, report.steps, outputs
        checkpoint.save(checkpoint_path, system.restorable(), progress, scene, preview.thumbs)
        report.checkpoint_frame = report.frames

    clock = time.perf_counter()
    report.timings["setup"] += clock - wall0
    if report.frames == 0:
        system.compute_density()  # the fields frame 0 draws and records
    try:
        with stop:
            for k in range(report.frames, n_frames):
                if k > 0:
                    while into_frame < stepping.steps_per_frame and not stop.requested:
                        system.step(stepping.dt)
                        into_frame += 1
                        report.steps += 1
                    report.simulated_time = report.steps * stepping.dt
                    clock = _lap(report, "simulate", clock)
                    if stop.requested:
                        report.status, report.reason = INTERRUPTED, stop.reason
                        break
                    problem = system.instability(report.simulated_time)
                    if problem:
                        report.status, report.reason = UNSTABLE, problem
                        write_npz(
                            out_dir / "unstable.npz",
                            particle_fields(system),
                            time=report.simulated_time,
                            step=report.steps,
                            frame=k,
                        )
                        break
                into_frame = 0
                if renderer is not None:
                    image = renderer.render(system.state, system.n_particles)
                    clock = _lap(report, "render", clock)
                    sink.append(k, image)
                    preview.offer(k, image)
                    clock = _lap(report, "encode", clock)
                if snapshots.due(k, last=k == n_frames - 1):
                    snapshots.take(system, frame=k, time=report.simulated_time, step=report.steps)
                    clock = _lap(report, "snapshots", clock)
                report.frames = k + 1
                bar.update(k + 1, f"t={report.simulated_time:.2f}s")
                if on_frame is not None:
                    on_frame(k, system)
                every = out.checkpoint_every
                if every and k % every == 0 and 0 < k < n_frames - 1:
                    save_checkpoint()
                    clock = _lap(report, "checkpoint", clock)
            else:
                report.simulated_time = report.steps * stepping.dt
            if report.status == INTERRUPTED:
                save_checkpoint()
    except KeyboardInterrupt:  # raised by code, not by a signal: the state may be mid-step
        report.status, report.reason = INTERRUPTED, "interrupted by Ctrl-C"
    finally:
        bar.finish()
        done = report.status == COMPLETED
        report.video = sink.finish(done)
        if done:  # nothing left to resume
            checkpoint_path.unlink(missing_ok=True)
            report.checkpoint_frame = None
        report.preview = preview.save()
        report.snapshots = len(snapshots.taken)
        report.layering = final_layering(scene, system)
        if outputs.get("solute_start") is not None and not system.non_finite_count():
            report.solute = solute_budget(system, outputs["solute_start"])
        report.wall_time = prior_wall + time.perf_counter() - wall0
        outputs["wall_time"] = report.wall_time
        write_manifest(report, scene, system, stepping, started, report.manifest)
    return report


class _StopRequest:
    """Turns Ctrl-C and SIGTERM into a request that the run loop honours between two steps,
    so a checkpoint always holds a whole number of steps (restores the old handlers on exit)."""

    def __init__(self):
        self.requested = False
        self.reason = ""

    def _handler(self, signum, frame):
        self.requested = True
        self.reason = (
            "interrupted by Ctrl-C" if signum == signal.SIGINT else "terminated by SIGTERM"
        )

    def __enter__(self):
        self._old = {s: signal.signal(s, self._handler) for s in (signal.SIGINT, signal.SIGTERM)}
        return self

    def __exit__(self, *exc):
        for s, handler in self._old.items():
            signal.signal(s, handler)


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
        "format": scene.output.format,
        "snapshots": report.snapshots,
        "checkpoint": CHECKPOINT_NAME if report.checkpoint_frame is not None else None,
        "checkpoint_frames": report.checkpoint_frame,
        "resumed_at_frame": report.resumed_at,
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
    text = json.dumps(_plain(data), indent=2) + "\n"
    atomic_write(path, lambda f: f.write(text.encode()))
