"""One member of a sweep, run inside a worker process: its scene, its metrics, its result.

A member's folder holds the usual run outputs (``config.json``, ``manifest.json``, the video
if asked for), ``started.json`` (written first: the member, its process and its node) and
``result.json``: ``status`` ("finished", "failed", or "interrupted": stopped by Ctrl-C or
SIGTERM, or its node died; run again by a re-run), ``reason``, the parameters, the metrics and
the ``node`` that ran it. ``result.json`` is written last and atomically, so a member
without one did not finish (a killed sweep) and is run again; a failed one is run again only
when asked. With a dataset requested the member also keeps ``trajectory.npz``
(:func:`.dataset.trajectory_arrays`): its particles' positions at every frame, their liquids
and LagrangeBench codes, and the solid-wall particles of the tank and the obstacles.

Metrics: the surge front at a time is :func:`taichi_sph.app.validation.measure.surge_front` at
the frame nearest that time; the final kinetic energy, ``sum m |v|^2 / 2`` at the last frame,
is summed on the host in float64 (so it does not depend on the number of threads); the speed
is the manifest's particle-steps per second.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
import traceback
from pathlib import Path

import numpy as np

from .dataset import TRAJECTORY, trajectory_arrays

RESULT = "result.json"
STARTED = "started.json"
FINISHED, FAILED, INTERRUPTED = "finished", "failed", "interrupted"  # the last runs again


def this_node() -> str:
    """The machine running this process: on a Ray node its address and the first 12 digits of
    its node id, elsewhere the host name."""
    ray = sys.modules.get("ray")
    if ray is not None and ray.is_initialized():
        node = ray.get_runtime_context().get_node_id()
        return f"{ray.util.get_node_ip_address()}/{node[:12]}"
    return socket.gethostname()


def read_started(folder: Path) -> dict | None:
    """A member's ``started.json`` (``member``, ``pid``, ``node``), None before it started."""
    try:
        return json.loads((Path(folder) / STARTED).read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def read_result(folder: Path) -> dict | None:
    """A member's ``result.json``, or None if it has none (not run, or not finished)."""
    try:
        return json.loads((Path(folder) / RESULT).read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


class _Recorder:
    """The ``on_frame`` hook of a member's run: metrics at the frames they need, and the
    trajectory when a dataset is wanted."""

    def __init__(self, scene, front_at, trajectory: bool, last: int):
        self.last = last
        self.fps = scene.render.fps
        self.spacing = scene.simulation.particle_spacing
        self.lower = scene.domain.lower
        self.wanted = {round(t * self.fps): t for t in front_at}
        self.fronts: dict[float, float] = {}
        self.positions: list[np.ndarray] | None = [] if trajectory else None
        self.types: np.ndarray | None = None
        self.kinetic = float("nan")

    def __call__(self, k: int, system) -> None:
        from ..validation.measure import surge_front

        if k in self.wanted:
            x, counts = system.positions(), system.neighbour_counts()
            self.fronts[self.wanted[k]] = surge_front(x, counts, self.spacing, self.lower)
        if self.positions is not None:
            self.positions.append(system.positions().astype(np.float32))
            if self.types is None:
                self.types = system.group_ids().astype(np.int32)
        if k == self.last:  # on the host in float64: the same bits whatever the threads
            v = system.velocities().astype(np.float64)
            self.kinetic = float(0.5 * np.sum(system.masses() * np.sum(v * v, axis=1)))


def run_member(task: dict) -> dict:
    """Run one member (``task``: ``index``, ``folder``, ``scene``, ``overrides``,
    ``parameters``, ``front_at``, ``metric_names``, ``arch``, ``threads``, ``video``,
    ``trajectory``) and return its result, also written to ``result.json``. Every problem of
    the member (bad parameters, a blow-up, an exception) becomes a failed result."""
    from ...outputs.jsonio import write_json

    folder = Path(task["folder"])
    folder.mkdir(parents=True, exist_ok=True)
    (folder / RESULT).unlink(missing_ok=True)
    result = {
        "member": task["index"],
        "status": FAILED,
        "reason": "",
        "parameters": task["parameters"],
        "metrics": dict.fromkeys(task["metric_names"]),
        "pid": os.getpid(),
        "node": this_node(),
    }
    write_json(folder / STARTED, {k: result[k] for k in ("member", "pid", "node")})
    start = time.perf_counter()
    try:
        result.update(_simulate(task, folder))
    except Exception as exc:  # a member's failure must not take the sweep down
        result["reason"] = _reason(exc)
        (folder / "error.txt").write_text(traceback.format_exc())
    result["wall_time"] = time.perf_counter() - start
    write_result(folder, result)
    return result


def _reason(exc: Exception) -> str:
    from ...scene.errors import ConfigError

    if isinstance(exc, ConfigError):
        return f"bad parameters: {exc}"
    return f"{exc.__class__.__name__}: {exc}".splitlines()[0]


def _simulate(task: dict, folder: Path) -> dict:
    from ...core import runtime
    from ...scene.build import frame_count
    from ...scene.loading import load_scene
    from ..run import COMPLETED, run_scene
    from ..run import INTERRUPTED as STOPPED

    overrides = list(task["overrides"])
    if not task["video"]:
        overrides.append('output.format="none"')
    overrides.append("output.checkpoint_every=0")
    scene = load_scene(task["scene"], overrides)
    threads = {"cpu_max_num_threads": task["threads"]} if task.get("threads") else {}
    runtime.init(task["arch"], scene.simulation.precision, quiet=True, **threads)
    recorder = _Recorder(scene, task["front_at"], task["trajectory"], frame_count(scene, None) - 1)
    report = run_scene(scene, folder, quiet=True, on_frame=recorder)
    metrics = {}
    for t in task["front_at"]:
        metrics[f"front_at_{t:g}s"] = recorder.fronts.get(t)
    names = task["metric_names"]
    if "final_kinetic_energy" in names:
        metrics["final_kinetic_energy"] = recorder.kinetic
    if "particle_steps_per_second" in names:
        manifest = json.loads(report.manifest.read_text())
        metrics["particle_steps_per_second"] = manifest["particle_steps_per_second"]
    if recorder.positions:
        from ...outputs.jsonio import atomic_write

        derived = json.loads((folder / "config.json").read_text())["derived"]
        arrays = trajectory_arrays(scene, recorder.positions, recorder.types, derived)
        atomic_write(folder / TRAJECTORY, lambda f: np.savez(f, **arrays))
    if report.status == STOPPED:  # Ctrl-C or SIGTERM: a re-run of the sweep runs it again
        return {"status": INTERRUPTED, "reason": report.reason}
    if report.status != COMPLETED:  # what it measured before it stopped is not a result
        return {"status": FAILED, "reason": report.reason}
    return {"status": FINISHED, "reason": report.reason, "metrics": metrics}


def write_result(folder: Path, result: dict) -> None:
    """``result.json`` of a member (atomically, non-finite numbers as null)."""
    from ...outputs.jsonio import write_json

    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / RESULT, result)
