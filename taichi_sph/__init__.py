"""taichi_sph: a 2D smoothed-particle-hydrodynamics fluid simulator on Taichi."""

from .liquid import Liquid, LiquidGroup
from .runtime import init
from .system import ParticleSystem

__version__ = "0.1.0"

__all__ = ["Liquid", "LiquidGroup", "ParticleSystem", "__version__", "init"]
