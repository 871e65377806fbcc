"""Reading a :class:`~taichi_sph.ParticleSystem`: its arrays by stable particle id, and the
diagnostics computed from them (health, momentum, energies, neighbour counts, wall force).

:class:`StateReadout` is the base class that gives :class:`~taichi_sph.ParticleSystem` these
methods; it reads what the system keeps (``_state``, ``_model``, ``_hash``, ``_n``,
``_masses``, ``_solid_groups``, ``groups``, ``solutes``, ``smoothing_length``, ``gravity``)
and calls its ``_ensure_ready`` and ``rebuild_hash``, and never changes the state.
"""

from __future__ import annotations

import math

import numpy as np

from . import diagnostics
from .liquid import Liquid
from .physics import floor_force
from .spatial_hash import SpatialHash
from .state import DIM, Model, ParticleState
from .timestep import StepLimit, max_speed, stable_step


class StateReadout:
    """The read-only half of a particle system (see the module text)."""

    # -- reading the state ------------------------------------------------------------------

    @property
    def n_particles(self) -> int:
        """Number of particles, including those added since the last step."""
        return self._n + sum(len(p) for p in self._pending_x)

    def stable_step(self) -> StepLimit:
        """The stable time step for this system's groups, ``h`` and gravity."""
        return stable_step(self.smoothing_length, self.groups, self.gravity)

    @property
    def particle_masses(self) -> np.ndarray:
        """Mass of one particle of each group (kg), shape (n_groups,), resolved at first use."""
        self._ensure_ready()
        return self._masses.copy()

    def _by_id(self, values: np.ndarray) -> np.ndarray:
        out = np.empty_like(values)
        out[self._state.pid.to_numpy()[: self._n]] = values
        return out

    def _read(self, name: str) -> np.ndarray:
        self._ensure_ready()
        return self._by_id(getattr(self._state, name).to_numpy()[: self._n])

    def positions(self) -> np.ndarray:
        """Positions (N, 2) in m, by stable id."""
        return self._read("x")

    def velocities(self) -> np.ndarray:
        """Velocities (N, 2) in m/s, by stable id."""
        return self._read("v")

    def accelerations(self) -> np.ndarray:
        """Accelerations (N, 2) in m/s^2 from the last :meth:`compute_acceleration`, by id."""
        return self._read("a")

    def densities(self) -> np.ndarray:
        """Densities (N,) in kg/m^2 from the last :meth:`compute_density`, by stable id."""
        return self._read("rho")

    def pressures(self) -> np.ndarray:
        """Pressures (N,) in Pa m from the last density sum's equation of state, by id."""
        return self._read("p")

    def masses(self) -> np.ndarray:
        """Mass (N,) of every particle in kg per unit depth, by id: its group's ``m``, with
        solutes ``m (1 + beta C)`` (a solid's whole mass, not what is left of it)."""
        if self.solutes:
            return self._read("mass").astype(np.float64)
        return np.nan_to_num(self._masses)[self.group_ids()]

    def concentrations(self) -> np.ndarray:
        """Solute concentration ``C`` (N,) of every particle, by id (0 for solid particles
        and for systems without solutes)."""
        if not self.solutes:
            return np.zeros(self.n_particles)
        return self._read("conc")

    def solid_fractions(self) -> np.ndarray:
        """Fraction ``phi`` (N,) of each particle's solid left, by id (1 for liquid particles;
        a solid particle at 0 has dissolved)."""
        if not self.solutes:
            return np.ones(self.n_particles)
        return self._read("phi")

    def solid_mask(self) -> np.ndarray:
        """True (N,) for the particles of solid groups, by id."""
        return self._solid_groups[self.group_ids()]

    def _solute_column(self) -> np.ndarray:
        """Per particle by id: ``phi`` for solid particles, ``C`` for liquid ones."""
        if not self.solutes:
            return np.zeros(self._n)
        return np.where(self.solid_mask(), self.solid_fractions(), self.concentrations())

    def total_solute(self) -> float:
        """Solute mass (kg per unit depth), dissolved plus solid:
        ``sum_liquid m C + sum_solid m phi``, summed in float64."""
        self._ensure_ready()
        masses = np.nan_to_num(self._masses)[self.group_ids()]
        return float(np.sum(masses * self._solute_column().astype(np.float64)))

    def group_ids(self) -> np.ndarray:
        """Group index of every particle (N,), by stable id."""
        return self._read("group")

    def liquid(self, pid: int) -> Liquid:
        """Particle ``pid`` as the method's :class:`~taichi_sph.Liquid` record."""
        return Liquid(
            position=self.positions()[pid],
            velocity=self.velocities()[pid],
            acceleration=self.accelerations()[pid],
            group=self.groups[int(self.group_ids()[pid])].name,
        )

    # -- diagnostics ------------------------------------------------------------------------

    def non_finite_count(self) -> int:
        """Particles whose position or velocity is NaN or infinite."""
        self._ensure_ready()
        return int(diagnostics.count_non_finite(self._state, self._n)) if self._n else 0

    def max_speed(self) -> float:
        """Largest particle speed (m/s)."""
        self._ensure_ready()
        return math.sqrt(diagnostics.max_speed_squared(self._state, self._n)) if self._n else 0.0

    def instability(self, t: float) -> str | None:
        """Why the state is unusable at time ``t`` (s): NaN or infinite values, or a particle
        faster than the sound speed allows (:func:`~taichi_sph.timestep.max_speed`); None
        when it is healthy."""
        bad = self.non_finite_count()
        if bad:
            return f"{bad} particle(s) have a NaN or infinite position or velocity at t = {t:.4g} s"
        top, limit = self.max_speed(), max_speed(self.groups)
        if top > limit:
            return (
                f"a particle reached {top:.3g} m/s, above the sound speed {limit:.3g} m/s, "
                f"at t = {t:.4g} s; lower simulation.dt or raise bulk_modulus or viscosity"
            )
        return None

    def total_momentum(self) -> np.ndarray:
        """``sum_i m_i v_i`` (2,) in kg m/s."""
        self._ensure_ready()
        diagnostics.momentum(self._state, self._model, self._n)
        return self._state.vector_sum.to_numpy().astype(np.float64)

    def kinetic_energy(self) -> float:
        """Kinetic energy (J per unit depth)."""
        self._ensure_ready()
        return float(diagnostics.kinetic_energy(self._state, self._model, self._n))

    def potential_energy(self) -> float:
        """Gravitational potential energy ``-sum m g.x`` (J per unit depth)."""
        self._ensure_ready()
        return float(diagnostics.potential_energy(self._state, self._model, self._n))

    def neighbour_counts(self) -> np.ndarray:
        """Real neighbours within ``h`` (the particle and wall images not counted), (N,) by id."""
        self.rebuild_hash()
        if self._n:
            out = self._state.scratch_i32
            diagnostics.count_neighbours(self._state, self._model, self._hash, self._n, out)
        return self._by_id(self._state.scratch_i32.to_numpy()[: self._n])

    def floor_force(self) -> np.ndarray:
        """Force (2,) in N/m that the mirrored floor exerts on the fluid at the current state
        (zero without mirror walls; densities must be current)."""
        self.rebuild_hash()
        if not (self._n and self._model.mirror_walls):
            return np.zeros(DIM)
        floor_force(self._state, self._model, self._hash, self._n)
        return self._state.vector_sum.to_numpy().astype(np.float64)

    def total_mass(self) -> float:
        """Sum of particle masses (kg per unit depth); with solutes each liquid particle's
        ``m (1 + beta C)`` and each solid particle's ``m phi`` (what is left of it)."""
        self._ensure_ready()
        if self.solutes:
            solid = self.solid_mask()
            mass = self._read("mass").astype(np.float64)
            mass[solid] *= self.solid_fractions()[solid]
            return float(np.sum(mass))
        counts = np.bincount(self.group_ids(), minlength=len(self.groups))
        return float(np.dot(counts, np.nan_to_num(self._masses)))

    @property
    def state(self) -> ParticleState:
        """The Taichi fields (sorted by cell; ``state.pid`` maps slots to stable ids)."""
        self._ensure_ready()
        return self._state

    @property
    def model(self) -> Model:
        """The static parameter fields."""
        self._ensure_ready()
        return self._model

    @property
    def spatial_hash(self) -> SpatialHash:
        """The spatial hash."""
        self._ensure_ready()
        return self._hash

    def bytes_per_particle(self) -> float:
        """Simulation memory (state plus hash) in bytes per particle."""
        return self.state.bytes_per_particle() + self.spatial_hash.bytes_per_particle()
