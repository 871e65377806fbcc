"""The method's Python-side objects: a liquid particle and the group of liquid it belongs to."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

Colour = tuple[float, float, float]

NUMERICAL_VISCOSITY_DIVISOR = 8.0
"""2D equivalence of Monaghan's artificial viscosity ``alpha`` and a kinematic viscosity:
``nu = alpha h c / 8`` (Monaghan 2005, Rep. Prog. Phys. 68, 1703, sec. 4.4)."""


def parse_colour(value: str | tuple[float, ...] | list[float]) -> Colour:
    """An RGB triple in [0, 1] from ``"#rrggbb"`` or a sequence of three numbers in [0, 1]."""
    if isinstance(value, str):
        text = value.strip().lstrip("#")
        if len(text) != 6 or any(c not in "0123456789abcdefABCDEF" for c in text):
            raise ValueError(f"colour must be '#rrggbb' or three numbers in [0, 1], got {value!r}")
        return tuple(int(text[k : k + 2], 16) / 255.0 for k in (0, 2, 4))  # type: ignore[return-value]
    rgb = tuple(float(c) for c in value)
    if len(rgb) != 3 or not all(0.0 <= c <= 1.0 for c in rgb):
        raise ValueError(f"colour must be '#rrggbb' or three numbers in [0, 1], got {value!r}")
    return rgb  # type: ignore[return-value]


@dataclass(frozen=True)
class LiquidGroup:
    """The properties shared by every particle of one liquid.

    Units are those of the 2D method: densities in kg/m^2, masses in kg (per unit depth),
    ``bulk_modulus`` ``k`` in m^2/s^2 with pressure ``p = k (rho - rho_0)`` and sound speed
    ``c = sqrt(k)``, ``viscosity`` ``mu`` in kg/s (the 2D dynamic viscosity).

    ``numerical_viscosity`` ``alpha`` (dimensionless) adds ``alpha rho_0 c h / 8`` to ``mu``:
    the viscosity that damps the method's acoustic noise, scaled with the resolution.

    ``particle_mass=None`` lets :class:`~taichi_sph.ParticleSystem` choose the mass that makes
    the initial particles' density equal ``reference_density`` in the least-squares sense.

    Solutes (:mod:`taichi_sph.solutes`): ``diffusivity`` ``D`` (m^2/s) of the solute in this
    liquid, ``solutal_expansion`` ``beta`` (``rho_0 (1 + beta C)``), the initial
    ``concentration`` ``C``. ``solid=True`` makes a group of fixed particles of solute (salt)
    that dissolve into the liquid around them at ``dissolution_rate`` (m^2/s) until the liquid
    there reaches the ``saturation`` concentration.
    """

    name: str
    reference_density: float
    bulk_modulus: float
    viscosity: float
    particle_mass: float | None = None
    colour: Colour | str = "#2f7fd8"
    numerical_viscosity: float = 0.0
    diffusivity: float = 0.0
    solutal_expansion: float = 0.0
    concentration: float = 0.0
    solid: bool = False
    saturation: float = 0.26
    dissolution_rate: float = 0.0
    rgb: Colour = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("LiquidGroup.name must not be empty")
        checks = (
            ("reference_density", self.reference_density, False),
            ("bulk_modulus", self.bulk_modulus, False),
            ("viscosity", self.viscosity, True),
            ("numerical_viscosity", self.numerical_viscosity, True),
            ("diffusivity", self.diffusivity, True),
            ("dissolution_rate", self.dissolution_rate, True),
            ("concentration", self.concentration, True),
        )
        for key, value, zero_ok in checks:
            if not math.isfinite(value) or value < 0 or (value == 0 and not zero_ok):
                rule = "must be >= 0" if zero_ok else "must be > 0"
                raise ValueError(f"LiquidGroup.{key} {rule}, got {value!r}")
        if self.particle_mass is not None and not (
            math.isfinite(self.particle_mass) and self.particle_mass > 0
        ):
            raise ValueError(f"LiquidGroup.particle_mass must be > 0, got {self.particle_mass!r}")
        if not math.isfinite(self.solutal_expansion):
            raise ValueError("LiquidGroup.solutal_expansion must be finite")
        if not 0.0 <= self.concentration <= 1.0:
            raise ValueError(
                f"LiquidGroup.concentration must lie in [0, 1], got {self.concentration!r}"
            )
        if not 0.0 < self.saturation <= 1.0:
            raise ValueError(f"LiquidGroup.saturation must lie in (0, 1], got {self.saturation!r}")
        object.__setattr__(self, "rgb", parse_colour(self.colour))

    @property
    def sound_speed(self) -> float:
        """``c = sqrt(k)`` in m/s, from ``p = k (rho - rho_0)``."""
        return math.sqrt(self.bulk_modulus)

    def effective_viscosity(self, smoothing_length: float) -> float:
        """``mu + alpha rho_0 c h / 8`` (kg/s): what the viscous term uses at this ``h``."""
        numerical = (
            self.numerical_viscosity
            * self.reference_density
            * self.sound_speed
            * smoothing_length
            / NUMERICAL_VISCOSITY_DIVISOR
        )
        return self.viscosity + numerical

    @property
    def has_solutes(self) -> bool:
        """True when this group needs the solute fields (diffusion, expansion, a solid, a
        concentration)."""
        return bool(
            self.diffusivity > 0
            or self.solutal_expansion != 0
            or self.solid
            or self.concentration > 0
        )


@dataclass(frozen=True)
class Liquid:
    """One liquid particle, as the method describes it: position, velocity, acceleration."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    group: str
