"""Where a sweep's members run: a local process pool here, or Ray (:mod:`.ray_engine`).

Both take the members' tasks and call ``done(result)`` as each member ends, and
``running(count)`` when the number of running members changes; neither retries a member on
its own (a re-run of the sweep decides that). The local pool is Python's
``concurrent.futures.ProcessPoolExecutor`` with fresh ("spawn") worker processes, one member
per process, so a member's Taichi runtime never outlives it.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import sys
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from .member import FAILED, INTERRUPTED, run_member

STOP_GRACE = 5.0  # s a running member has to stop after SIGTERM before it is killed


def worker_died(task: dict, why: str) -> dict:
    """The failed result of a member whose worker process died."""
    return {
        "member": task["index"],
        "status": FAILED,
        "reason": f"its worker died ({why})",
        "parameters": task["parameters"],
        "metrics": dict.fromkeys(task["metric_names"]),
    }


def interrupted(task: dict, why: str) -> dict:
    """The result of a member stopped before it finished, run again by a re-run."""
    return {**worker_died(task, why), "status": INTERRUPTED, "reason": why}


def run_local(tasks: list[dict], workers: int, done: Callable, running: Callable) -> None:
    """Run ``tasks`` on ``workers`` local processes. On ``KeyboardInterrupt`` (Ctrl-C, or
    SIGTERM as the sweep command turns it) nothing new starts, the running members get
    SIGTERM (they stop between two steps; one still running after :data:`STOP_GRACE` is
    killed) and are recorded as interrupted, and the interrupt is raised again."""
    if not tasks:
        return
    options = {"mp_context": multiprocessing.get_context("spawn")}
    if sys.version_info >= (3, 11):  # one member per process (3.10 reuses processes)
        options["max_tasks_per_child"] = 1
    pool = ProcessPoolExecutor(workers, **options)
    queue = iter(tasks)  # submitted one at a time as workers free up: nothing waits in the pool
    futures: dict = {}
    in_flight: set = set()

    def submit_next() -> None:
        task = next(queue, None)
        if task is not None:
            future = pool.submit(run_member, task)
            futures[future] = task
            in_flight.add(future)

    for _ in range(workers):
        submit_next()
    try:
        while in_flight:
            running(len(in_flight))
            finished, _ = wait(in_flight, return_when=FIRST_COMPLETED)
            for future in finished:
                in_flight.discard(future)
                try:
                    done(future.result())
                except BrokenProcessPool:
                    done(worker_died(futures[future], "the process pool broke"))
                submit_next()
    except KeyboardInterrupt:
        processes = list((getattr(pool, "_processes", None) or {}).values())
        for process in processes:
            if process.is_alive():
                process.terminate()  # SIGTERM: the member stops between two steps
        stopped, _ = wait(in_flight, timeout=STOP_GRACE)
        for process in processes:  # one that did not stop in time is killed
            if process.is_alive():
                process.kill()
        pool.shutdown(wait=False, cancel_futures=True)
        for future in list(in_flight):
            result = None
            if future in stopped:  # (one that died of the signal before its run began: none)
                with contextlib.suppress(Exception):
                    result = future.result()
            done(result or interrupted(futures[future], "the sweep was interrupted"))
        running(0)
        raise
    pool.shutdown(wait=True)
    running(0)
