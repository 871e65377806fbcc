"""Members on Ray: a local instance (``address="local"``) or a cluster of several nodes.

Each member is one Ray task of one CPU in a fresh worker process (``max_calls=1``, as the local
pool runs one member per process), never retried by Ray (a re-run of the sweep decides that).
Its result names the node that ran it (``node``: the node's address and the first 12 digits of
its Ray node id).

Where the files go: the driver writes a random token into the sweep's output folder; a member
whose node reads the same token there (a shared file system, or this machine) writes its folder
in place. A node that cannot see it runs the member in a temporary folder and returns the
folder's files with the result through Ray's object store; the driver writes them into the
member's folder. Either way the driver holds every finished member's files.

A node that dies takes its running members with it: they are recorded as interrupted (with
the node that ran them) and run again by a re-run of the sweep, while what finished anywhere
before is kept. Ctrl-C cancels the queued members and records the running ones as interrupted.
"""

from __future__ import annotations

import os
import secrets
import tempfile
from collections.abc import Callable
from pathlib import Path

from ...outputs.jsonio import atomic_write
from .engines import interrupted, worker_died
from .member import read_started, run_member

TOKEN = ".sweep_token"
"""File in the sweep's output folder that tells a node it sees the driver's files."""
STOP_WAIT = 120.0
"""Seconds the driver waits for a cancelled running member to report after Ctrl-C."""


def run_on_node(task: dict, token: str) -> dict:
    """The Ray task: run the member where its folder is visible, or in a temporary folder
    whose files come back with the result (``{"result": ..., "files": {name: bytes}}``)."""
    folder = Path(task["folder"])
    try:
        sees = (folder.parent / TOKEN).read_text() == token
    except OSError:
        sees = False
    if sees:
        return {"result": run_member(task)}
    with tempfile.TemporaryDirectory(prefix="taichi_sph_member_") as tmp:
        local = Path(tmp) / folder.name
        result = run_member({**task, "folder": str(local)})
        files = {str(p.relative_to(local)): p.read_bytes() for p in local.rglob("*") if p.is_file()}
    return {"result": result, "files": files}


def receive(folder: Path, reply: dict) -> dict:
    """Write a reply's returned files into ``folder`` (``result.json`` last) and return its
    result."""
    files = reply.get("files") or {}
    folder.mkdir(parents=True, exist_ok=True)
    for name in sorted(files, key=lambda n: n == "result.json"):
        target = folder / name
        target.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(target, lambda f, data=files[name]: f.write(data))
    return reply["result"]


def run_ray(
    tasks: list[dict], workers: int, address: str, done: Callable, running: Callable
) -> None:
    """Run ``tasks`` on Ray at ``address`` ("local": a new instance here with ``workers``
    CPUs; anything else: that cluster, for example ``auto`` or ``HOST:6379``)."""
    try:
        import ray
    except ImportError:
        raise RuntimeError("the Ray engine needs Ray: pip install 'taichi_sph[sweep]'") from None
    if not tasks:
        return
    token = secrets.token_hex(16)
    out = Path(tasks[0]["folder"]).parent
    out.mkdir(parents=True, exist_ok=True)
    (out / TOKEN).write_text(token)
    started_here = not ray.is_initialized()
    if started_here:
        if address == "local":
            env = {"env_vars": {"PYTHONPATH": _python_path()}}
            ray.init(  # address="local": its own instance, even with a cluster on this machine
                address="local",
                num_cpus=workers,
                include_dashboard=False,
                log_to_driver=False,
                runtime_env=env,
            )
        else:
            ray.init(address=address, log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=1, max_retries=0, max_calls=1)(run_on_node)
        refs = {remote.remote(task, token): task for task in tasks}
        pending = list(refs)
        try:
            while pending:
                running(min(workers, len(pending)))
                ready, pending = ray.wait(pending, num_returns=1)
                for ref in ready:
                    try:
                        done(receive(Path(refs[ref]["folder"]), ray.get(ref)))
                    except ray.exceptions.NodeDiedError:
                        done(_lost(refs[ref], "its node died", node_died=True))
                    except ray.exceptions.RayError as exc:
                        done(_lost(refs[ref], _first_line(exc), node_died=False))
        except KeyboardInterrupt:  # queued members cancelled, running ones interrupted
            for ref in pending:
                ray.cancel(ref, force=False)
            for ref in pending:
                try:
                    done(receive(Path(refs[ref]["folder"]), ray.get(ref, timeout=STOP_WAIT)))
                except (ray.exceptions.RayError, KeyboardInterrupt):
                    done(interrupted(refs[ref], "the sweep was interrupted"))
            raise
        finally:
            running(0)
    finally:
        if started_here:
            ray.shutdown()


def _lost(task: dict, why: str, node_died: bool) -> dict:
    """The result of a member whose task ended without one: interrupted (run again) when its
    node died, failed otherwise; with the node that ran it, as the member recorded it."""
    result = interrupted(task, why) if node_died else worker_died(task, why)
    return {**result, "node": (read_started(Path(task["folder"])) or {}).get("node")}


def _first_line(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else exc.__class__.__name__


def _python_path() -> str:
    """This package's parent folder before the caller's ``PYTHONPATH``, so that Ray's workers
    import the same taichi_sph and still find what the caller's path holds."""
    here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    return os.pathsep.join(p for p in (here, os.environ.get("PYTHONPATH", "")) if p)
