"""Tolerance checks and resolution changes shared by the validation cases."""

import dataclasses
import time
from dataclasses import dataclass

from ...core.schemes import SCHEMES
from ...scene.build import at_resolution, build_system, with_simulation
from ...scene.schema import SceneConfig

__all__ = [
    "Check",
    "SampledRun",
    "advance",
    "at_resolution",
    "for_information",
    "other_wall_models",
    "run_facts",
    "run_resolutions",
]


@dataclass(frozen=True)
class Check:
    """One figure against its tolerance: ``value <= limit`` (or ``>=`` when ``at_least``)."""

    name: str
    value: float
    limit: float
    unit: str = ""
    at_least: bool = False
    enforced: bool = True  # False: reported for information only

    @property
    def passed(self) -> bool:
        """Whether the figure meets its tolerance."""
        return bool(self.value >= self.limit if self.at_least else self.value <= self.limit)

    def as_dict(self) -> dict:
        """JSON-ready form."""
        return {**dataclasses.asdict(self), "passed": self.passed}


def other_wall_models(scene: SceneConfig) -> list[SceneConfig]:
    """``scene`` with each wall model its scheme knows other than its own."""
    models = SCHEMES[scene.simulation.scheme].wall_models
    own = scene.simulation.wall_model or models[0]  # the scheme's default
    return [with_simulation(scene, wall_model=m) for m in models if m != own]


def run_resolutions(scene: SceneConfig, resolutions, compare_walls: bool, simulate, evaluate):
    """``(runs, others)``: ``scene`` at each resolution, coarsest first, and with each of its
    scheme's other wall models at the finest (when ``compare_walls``), every run updated with
    ``evaluate(run)``."""

    def evaluated(variant, n):
        run = simulate(variant, n)
        run.update(evaluate(run))
        return run

    runs = [evaluated(scene, n) for n in sorted(resolutions)]
    variants = other_wall_models(scene) if compare_walls else ()
    return runs, [evaluated(v, max(resolutions)) for v in variants]


def for_information(run: dict, tag: str, count: int, also: tuple[str, ...] = ()) -> list[Check]:
    """The first ``count`` checks of ``run`` and those after them whose names start with one
    of ``also``, named with ``[tag]``, reported only."""
    picked = run["checks"][:count]
    picked += [c for c in run["checks"][count:] if c["name"].startswith(also)]
    return [
        Check(
            f"{c['name']} [{tag}]", c["value"], c["limit"], at_least=c["at_least"], enforced=False
        )
        for c in picked
    ]


def run_facts(system, resolution: int, dt: float, steps: int, start: float, status: str) -> dict:
    """What every case records of a run: resolution, particles, step, steps, wall time (since
    ``start``, a ``time.perf_counter()``), status and wall model."""
    return {
        "resolution": resolution,
        "particles": system.n_particles,
        "dt": dt,
        "steps": steps,
        "wall_time": time.perf_counter() - start,
        "status": status,
        "wall_model": system.wall_model,
    }


def advance(system, steps: int, dt: float, t: float) -> bool:
    """``steps`` steps of ``dt`` from time ``t``; whether the system went unstable."""
    for _ in range(steps):
        system.step(dt)
    return bool(system.instability(t + steps * dt))


class SampledRun:
    """A case's scene at ``resolution`` particles over ``length`` (m), stepped to its duration
    and sampled ``per_second`` times a simulated second: iterating gives the system at each
    sample (``t = 0`` first), and stops early if the run goes unstable."""

    def __init__(self, scene: SceneConfig, length: float, resolution: int, per_second: float):
        self.scene = at_resolution(scene, length, resolution)
        self.resolution = resolution
        self.system = build_system(self.scene)
        self.dt = self.system.stable_step().dt
        self.steps = max(1, int(round(1.0 / (per_second * self.dt))))
        self.t: list[float] = []
        self.status = "completed"
        self.start = time.perf_counter()

    def __iter__(self):
        end = self.scene.simulation.duration - 0.5 * self.steps * self.dt
        while not self.t or self.t[-1] < end:
            if self.t and advance(self.system, self.steps, self.dt, self.t[-1]):
                self.status = "unstable"
                return
            self.t.append(len(self.t) * self.steps * self.dt)
            yield self.system

    def facts(self) -> dict:
        """:func:`run_facts` of the run, with the sample times ``t``."""
        steps = (len(self.t) - 1) * self.steps
        facts = run_facts(self.system, self.resolution, self.dt, steps, self.start, self.status)
        return {**facts, "t": self.t}
