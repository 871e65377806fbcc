"""Reading a particle system: its arrays by stable particle id, and the diagnostics computed
from them (health, momentum, energies, neighbour counts, wall force, solute budget).

A :class:`Readout` is given the parts it reads (the built
:class:`~taichi_sph.core.device.DeviceState`, the :class:`~taichi_sph.core.spec.SystemSpec`,
the scheme and the groups' masses) and never changes the particles;
:class:`~taichi_sph.ParticleSystem`'s readers are its methods.
"""

from __future__ import annotations

import math

import numpy as np

from . import diagnostics, stepping
from .device import DeviceState
from .fields import DIM
from .liquid import Liquid
from .spec import SystemSpec


class Readout:
    """The read-only view of a system (see the module text)."""

    def __init__(self, device: DeviceState, spec: SystemSpec, scheme, masses: np.ndarray):
        self.device = device
        self.spec = spec
        self.scheme = scheme
        self.masses_of_groups = np.asarray(masses)

    def _device(self) -> DeviceState:
        return self.device

    def array(self, name: str) -> np.ndarray:
        """The field ``name`` (see :data:`~taichi_sph.core.fields.FIELDS`) by stable id."""
        return self.device.arrays()[name]

    def group_masses(self) -> np.ndarray:
        """Each group's particle mass (G,), as the first step uses them."""
        return np.nan_to_num(self.masses_of_groups)

    def liquid(self, pid: int) -> Liquid:
        """Particle ``pid`` as the method's :class:`~taichi_sph.Liquid` record."""
        a = self.device.arrays()
        return Liquid(
            position=a["x"][pid],
            velocity=a["v"][pid],
            acceleration=a["a"][pid],
            group=self.spec.groups[int(a["group"][pid])].name,
        )

    def masses(self) -> np.ndarray:
        """Mass (N,) of every particle in kg per unit depth: its group's ``m``, with solutes
        ``m (1 + beta C)`` (a solid's whole mass, not what is left of it)."""
        if self.spec.solutes:
            return self.array("mass").astype(np.float64)
        return self.group_masses()[self.array("group")]

    def concentrations(self) -> np.ndarray:
        """``C`` (N,) of every particle (0 for solids and without solutes)."""
        if not self.spec.solutes:
            return np.zeros(self._device().n)
        return self.array("conc")

    def solid_fractions(self) -> np.ndarray:
        """``phi`` (N,) of every particle (1 for liquids)."""
        if not self.spec.solutes:
            return np.ones(self._device().n)
        return self.array("phi")

    def solid_mask(self) -> np.ndarray:
        """True (N,) for the particles of solid groups."""
        return self.spec.solid_groups[self.array("group")]

    def solute_column(self) -> np.ndarray:
        """Per particle: ``phi`` for solid particles, ``C`` for liquid ones."""
        if not self.spec.solutes:
            return np.zeros(self._device().n)
        return np.where(self.solid_mask(), self.solid_fractions(), self.concentrations())

    def total_solute(self) -> float:
        """``sum_liquid m C + sum_solid m phi`` (kg per unit depth), in float64."""
        masses = self.group_masses()[self.array("group")]
        return float(np.sum(masses * self.solute_column().astype(np.float64)))

    def total_mass(self) -> float:
        """Sum of particle masses (kg per unit depth); with solutes each liquid particle's
        ``m (1 + beta C)`` and each solid particle's ``m phi`` (what is left of it)."""
        if self.spec.solutes:
            solid = self.solid_mask()
            mass = self.array("mass").astype(np.float64)
            mass[solid] *= self.solid_fractions()[solid]
            return float(np.sum(mass))
        counts = np.bincount(self.array("group"), minlength=len(self.spec.groups))
        return float(np.dot(counts, self.group_masses()))

    # -- reductions on the device -------------------------------------------------------------

    def non_finite_count(self) -> int:
        """Particles whose position or velocity is NaN or infinite."""
        d = self._device()
        return int(diagnostics.count_non_finite(d.state, d.n_total)) if d.n else 0

    def max_speed(self) -> float:
        """Largest particle speed (m/s)."""
        d = self._device()
        return math.sqrt(diagnostics.max_speed_squared(d.state, d.n_total)) if d.n else 0.0

    def instability(self, t: float) -> str | None:
        """Why the state is unusable at time ``t`` (s): NaN or infinite values, or a particle
        faster than the scheme allows; None when it is healthy."""
        bad = self.non_finite_count()
        if bad:
            return f"{bad} particle(s) have a NaN or infinite position or velocity at t = {t:.4g} s"
        top, limit = self.max_speed(), self.scheme.max_speed(self.spec.groups)
        if top > limit:
            return (
                f"a particle reached {top:.3g} m/s, above the sound speed {limit:.3g} m/s, "
                f"at t = {t:.4g} s; lower simulation.dt or raise {self.scheme.blow_up_hint}"
            )
        return None

    def total_momentum(self) -> np.ndarray:
        """``sum_i m_i v_i`` (2,) in kg m/s."""
        d = self._device()
        diagnostics.momentum(d.state, d.params, d.n_total)
        return d.state.vector_sum.to_numpy().astype(np.float64)

    def kinetic_energy(self) -> float:
        """Kinetic energy (J per unit depth)."""
        d = self._device()
        return float(diagnostics.kinetic_energy(d.state, d.params, d.n_total))

    def potential_energy(self) -> float:
        """Gravitational potential energy ``-sum m g.x`` (J per unit depth)."""
        d = self._device()
        return float(diagnostics.potential_energy(d.state, d.params, d.n_total))

    def elastic_energy(self) -> float | None:
        """The energy stored in the liquids' compression (J per unit depth), where the scheme
        stores one (``stores_elastic_energy``: delta-SPH's
        :func:`~taichi_sph.core.schemes.delta_setup.elastic_energy`), else None; solid
        particles take no part."""
        if not self.scheme.stores_elastic_energy:
            return None
        a = self._device().arrays()
        liquid = ~self.solid_mask()
        return self.scheme.elastic_energy(
            self.spec.groups,
            a["rho"][liquid],
            self.masses()[liquid],
            a["group"][liquid],
            self.concentrations()[liquid],
        )

    def neighbour_counts(self) -> np.ndarray:
        """Real neighbours within the support radius (the particle and wall images not
        counted), (N,) by id."""
        d = self._device()
        d.rebuild_hash()
        if not d.n:
            return np.zeros(0, dtype=np.int32)
        diagnostics.count_neighbours(
            self.scheme, d.state, d.params, d.grid, d.n_total, d.state.scratch_i32
        )
        d.version += 1
        return d.arrays()["scratch_i32"]

    def floor_force(self) -> np.ndarray:
        """Force (2,) in N/m that the floor exerts on the fluid at the current state, as the
        scheme measures it (zero where it has none; densities must be current)."""
        d = self._device()
        d.rebuild_hash()
        if not (d.n and self.scheme.measures_floor_force):
            return np.zeros(DIM)
        stepping.floor_force(self.scheme, d.state, d.params, d.grid, d.n_total)
        return d.state.vector_sum.to_numpy().astype(np.float64)

    def probes(self, sampler) -> np.ndarray:
        """One sample of a :class:`~taichi_sph.core.probes.ProbeSampler` (built with this
        system's scheme), on the hash of the last step or sort (rebuilt only if the particles
        were moved otherwise)."""
        d = self._device()
        if not (d.hash_current or d.grid.counted):
            d.rebuild_hash()
        return sampler.read(d.state, d.params, d.grid)

    def walls(self) -> dict[str, np.ndarray]:
        """The scheme's wall particles (none for a scheme without them), in the order they
        were made: ``x`` (M, 2), the state the fluid gives them, ``p``, ``rho``, ``v``, and
        an obstacle's particle's way to the face it backs, ``face`` (zero for the tank's)."""
        every = self._device().arrays(walls=True)
        n = self._device().n
        return {k: every[k][n:] for k in ("x", "p", "rho", "v", "face") if k in every}
