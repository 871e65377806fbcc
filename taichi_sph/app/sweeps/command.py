"""``python -m taichi_sph sweep SWEEP.toml [--workers N] [--address ADDRESS] ...``

Runs every member of the sweep (:mod:`.spec`) in ``OUT/member_NNN/`` (default
``out/sweep_NAME``), skipping members already finished and, unless ``--retry-failed``, those
that failed; then writes ``summary.csv``, ``summary.json`` and ``summary.png`` (and with
``--dataset lagrangebench`` the dataset of :mod:`.dataset`). ``members.json`` records which
parameters each member number stands for, so a re-run with another sweep file in the same
folder is refused. Exit status: 0 every member finished, 1 some failed (each with its reason
in the summary), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from pathlib import Path

from ...core.runtime import ARCHES
from ...scene.errors import ConfigError
from ..progress import ProgressBar
from . import dataset as datasets
from .lagrangebench import CONNECTIVITY_SPACINGS, DatasetError
from .member import FAILED, FINISHED, INTERRUPTED, RESULT, read_result, write_result
from .spec import SweepSpec, load_sweep
from .summary import plot, rows, write_tables

EXIT_OK, EXIT_FAILED_MEMBERS, EXIT_BAD_INPUT = 0, 1, 2


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m taichi_sph sweep",
        description="Run a parameter sweep of a scene and summarise its members.",
    )
    p.add_argument("sweep", help="sweep file (.toml), or the name of a built-in sweep")
    p.add_argument("--out", type=Path, help="output folder (default: ./out/sweep_NAME)")
    p.add_argument("--workers", type=int, default=1, help="members run at once (default 1)")
    p.add_argument(
        "--address",
        help="a Ray cluster's address, or 'local' for a Ray instance "
        "started here (default: a local process pool, no Ray)",
    )
    p.add_argument("--arch", choices=list(ARCHES), default="cpu", help="each member's backend")
    p.add_argument("--retry-failed", action="store_true", help="run failed members again")
    p.add_argument(
        "--dataset",
        choices=datasets.FORMATS,
        help="also write the finished members' trajectories as an ML dataset",
    )
    p.add_argument(
        "--connectivity-radius",
        type=float,
        default=CONNECTIVITY_SPACINGS,
        metavar="SPACINGS",
        help="the dataset's connectivity radius in particle spacings "
        f"(default {CONNECTIVITY_SPACINGS:g}, LagrangeBench's)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    return p


def sweep_path(text: str) -> Path:
    """A sweep file's path: as given, or a built-in sweep (``configs/sweeps/NAME.toml``)."""
    from ...scene.loading import scenes_dir

    path = Path(text)
    builtin = scenes_dir() / "sweeps" / f"{text}.toml"
    return builtin if not path.exists() and builtin.exists() else path


def member_folder(out: Path, index: int) -> Path:
    return out / f"member_{index:03d}"


def tasks_to_run(
    spec: SweepSpec, out: Path, *, arch: str, workers: int, retry: bool, trajectories: bool
) -> list[dict]:
    """The members that still have to run, as worker tasks."""
    names = spec.metrics.names()
    threads = max(1, (os.cpu_count() or 1) // max(1, workers))
    tasks = []
    for index, values in enumerate(spec.members()):
        folder = member_folder(out, index)
        result = read_result(folder)
        status = None if result is None else result["status"]
        complete = not trajectories or datasets.has_trajectory(folder)
        if (status == FINISHED and complete) or (status == FAILED and not retry):
            continue
        tasks.append(
            {
                "index": index,
                "folder": str(folder),
                "scene": spec.scene,
                "overrides": spec.overrides(values),
                "parameters": values,
                "front_at": list(spec.metrics.front_at),
                "metric_names": names,
                "arch": arch,
                "threads": threads,
                "video": spec.video,
                "trajectory": trajectories,
            }
        )
    return tasks


def _claim(out: Path, spec: SweepSpec) -> None:
    """Record (or check) which parameters each member number stands for."""
    record = {
        "sweep": spec.name,
        "scene": spec.scene,
        "set": list(spec.fixed),
        "members": spec.members(),
    }
    path = out / "members.json"
    if path.exists():
        if json.loads(path.read_text()) != json.loads(json.dumps(record)):
            raise ConfigError(
                str(path),
                "",
                "this folder holds another sweep (its members "
                "differ from this file's); choose another --out",
            )
        return
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=2) + "\n")


def _check_keys(spec: SweepSpec, label: str) -> None:
    """Refuse a parameter whose key the scene does not have, before any member runs (a bad
    value is a member's own failure, recorded with its reason)."""
    from ...scene.loading import load_scene

    for parameter in spec.parameters:
        try:
            load_scene(spec.scene, spec.overrides({parameter.key: parameter.values[0]}))
        except ConfigError as exc:
            if exc.rule.startswith("unknown key"):
                raise ConfigError(
                    label, f"parameters: {exc.key}", exc.rule, suggestion=exc.suggestion
                ) from None


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv: list[str]) -> int:
    args = parser().parse_args(argv)
    if args.workers < 1:
        return _fail("--workers must be at least 1")
    try:
        spec = load_sweep(sweep_path(args.sweep))
        from ...scene.loading import load_scene

        load_scene(spec.scene, spec.fixed)  # the base scene itself must be sound
        _check_keys(spec, str(sweep_path(args.sweep)))
        if args.dataset:
            datasets.check_plan(spec)
        out = args.out if args.out is not None else Path("out") / f"sweep_{spec.name}"
        _claim(out, spec)
    except (ConfigError, DatasetError) as exc:
        return _fail(str(exc))
    if not args.connectivity_radius > 0:
        return _fail("--connectivity-radius must be a positive number of spacings")
    tasks = tasks_to_run(
        spec,
        out,
        arch=args.arch,
        workers=args.workers,
        retry=args.retry_failed,
        trajectories=args.dataset is not None,
    )
    members = spec.members()
    counts = {"done": len(members) - len(tasks), "failed": 0, "running": 0}
    bar = ProgressBar(len(members), f"sweep {spec.name}", enabled=not args.quiet)

    def show() -> None:
        bar.update(counts["done"], f"({counts['running']} running, {counts['failed']} failed)")

    def done(result: dict) -> None:
        counts["done"] += result["status"] != INTERRUPTED
        counts["failed"] += result["status"] == FAILED
        if result["status"] != FINISHED:
            folder = member_folder(out, result["member"])
            if read_result(folder) is None:  # a worker that died (or was killed) wrote nothing
                write_result(folder, result)
        show()

    def running(n: int) -> None:
        counts["running"] = n
        show()

    start = time.perf_counter()
    show()
    from .engines import run_local
    from .ray_engine import run_ray

    # Ctrl-C and SIGTERM stop the sweep (SIGINT too is set: a shell may start it ignored)
    previous = {s: signal.signal(s, _interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        if args.address:
            run_ray(tasks, args.workers, args.address, done, running)
        else:
            run_local(tasks, args.workers, done, running)
    except RuntimeError as exc:
        bar.finish()
        return _fail(str(exc))
    except KeyboardInterrupt:
        bar.finish()
        print(
            "sweep interrupted: its running members were stopped and recorded as interrupted; "
            "run it again to finish them and the rest",
            file=sys.stderr,
        )
        return 130
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    bar.finish()
    wall = time.perf_counter() - start
    return _report(spec, out, args, wall, ran=len(tasks))


def _report(spec: SweepSpec, out: Path, args, wall: float, ran: int) -> int:
    results = []
    for index, values in enumerate(spec.members()):
        result = read_result(member_folder(out, index))
        if result is None:
            result = {
                "member": index,
                "status": "not run",
                "reason": "no result",
                "parameters": values,
                "metrics": {},
            }
        results.append(result)
    keys = [p.key for p in spec.parameters]
    names = spec.metrics.names()
    table = rows(results, keys, names)
    info = {
        "sweep": spec.name,
        "scene": spec.scene,
        "set": list(spec.fixed),
        "workers": args.workers,
        "engine": f"ray ({args.address})" if args.address else "local process pool",
        "wall_time_this_run": wall,
        "members_run_this_time": ran,
    }
    csv_path, json_path = write_tables(out, table, info)
    figure = plot(out, table, keys, names)
    failed = [r for r in table if r["status"] != FINISHED]
    dataset_path, refused = None, False
    if args.dataset:
        finished = {
            r["member"]: member_folder(out, r["member"])
            for r in table
            if r["status"] == FINISHED and datasets.has_trajectory(member_folder(out, r["member"]))
        }
        try:
            dataset_path = datasets.write_lagrangebench(
                out, finished, spec.seed, spec.name, args.connectivity_radius
            )
        except ImportError:
            return _fail("--dataset needs h5py: pip install 'taichi_sph[sweep]'")
        except DatasetError as exc:
            print(f"error: no dataset written: {exc}", file=sys.stderr)
            refused = True
    if not args.quiet:
        print(
            f"{len(table)} members: {len(table) - len(failed)} finished, {len(failed)} "
            f"failed ({ran} run now in {wall:.1f} s on {info['engine']}, "
            f"{args.workers} worker(s))"
        )
        for r in failed:
            print(f"  member {r['member']} {r['status']}: {r['reason']}")
        print(
            f"wrote {csv_path}, {json_path.name}, {figure.name}"
            + (f" and {dataset_path}" if dataset_path else "")
        )
    return EXIT_FAILED_MEMBERS if failed or refused else EXIT_OK


def _fail(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT


__all__ = ["RESULT", "main"]
