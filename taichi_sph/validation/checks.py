"""Tolerance checks and resolution changes shared by the validation cases."""

import dataclasses
from dataclasses import dataclass

from ..config import SceneConfig
from ..system import WALL_MODELS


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


def at_resolution(scene: SceneConfig, length: float, particles_across: int) -> SceneConfig:
    """``scene`` with ``particles_across`` spacings over ``length`` (m), keeping ``h/spacing``."""
    sim = scene.simulation
    ratio = sim.smoothing_length / sim.particle_spacing
    spacing = length / particles_across
    return dataclasses.replace(
        scene,
        simulation=dataclasses.replace(
            sim, particle_spacing=spacing, smoothing_length=ratio * spacing
        ),
    )


def other_wall_models(scene: SceneConfig) -> list[SceneConfig]:
    """``scene`` with each wall model other than its own."""
    return [
        dataclasses.replace(
            scene, simulation=dataclasses.replace(scene.simulation, wall_model=model)
        )
        for model in WALL_MODELS
        if model != scene.simulation.wall_model
    ]
