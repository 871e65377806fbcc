"""The particle system: liquid groups in a tank, stepped by a scheme.

:class:`ParticleSystem` holds its parts: the checked :class:`~taichi_sph.core.spec.SystemSpec`,
the scheme object, the particles added but not yet on the device
(:class:`~taichi_sph.core.particles.PendingParticles`), the
:class:`~taichi_sph.core.device.DeviceState` built from them on first use (one upload, the
mass fit of :func:`~taichi_sph.core.masses.fit_masses`, the solute Laplacian's calibration)
and a :class:`~taichi_sph.core.readout.Readout` of it.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence

import numpy as np

from . import runtime, stepping
from .building import build_device, release
from .device import DeviceState
from .liquid import Liquid, LiquidGroup
from .obstacles import Obstacle
from .particles import PendingParticles
from .readout import Readout
from .schemes import scheme_class
from .spec import SystemSpec
from .timestep import StepLimit, checked_dt


def _reader(name: str, doc: str, *args):
    """A method that returns ``self.read.<name>(*args)``
    (:class:`~taichi_sph.core.readout.Readout`)."""

    def method(self):
        return getattr(self.read, name)(*args)

    method.__name__, method.__doc__ = name, doc
    return method


class ParticleSystem:
    """Liquid groups in a rectangular tank, stepped by a scheme (by default the method
    description's, :mod:`taichi_sph.core.schemes.muller2003`).

    ``domain=((x0, y0), (x1, y1))`` is the box (m) whose walls reflect particles with
    ``wall_restitution`` ``d`` (the fraction of velocity kept at a bounce); ``wall_model``
    says how else the walls act on the fluid (the scheme's choices, the first by default: for
    Mueller 2003 ``reflect``, ``mirror`` or ``mirror_no_slip``, for delta-SPH ``free_slip``,
    ``no_slip`` or ``wall_function``), and the reflection stays as the safety net that keeps
    every particle inside. ``particle_spacing`` (m) is the initial lattice spacing, which
    delta-SPH needs. ``scheme`` names a registered scheme and ``options`` are its own (a
    mapping or its ``Options`` model; ``pressure_term`` is the Mueller 2003 option).
    ``obstacles`` are fixed :class:`~taichi_sph.core.obstacles.Obstacle` segments, polylines
    and boxes inside the tank. ``smoothing_length`` is ``h`` (m); ``gravity`` is ``g`` (m/s^2).

    Particle arrays returned by :meth:`positions` and friends are always in the order the
    particles were added (stable ids), whatever order the spatial hash keeps them in.
    """

    def __init__(
        self,
        *,
        domain: Sequence[Sequence[float]],
        smoothing_length: float,
        groups: Sequence[LiquidGroup],
        gravity: Sequence[float] = (0.0, -9.81),
        wall_restitution: float = 0.75,
        wall_model: str | None = None,
        pressure_term: str | None = None,
        obstacles: Sequence[Obstacle] = (),
        scheme: str = "muller2003",
        options=None,
        particle_spacing: float | None = None,
    ):
        cls = scheme_class(scheme)
        if pressure_term is not None or isinstance(options, dict) or options is None:
            given = dict(options or {})
            if pressure_term is not None:
                given["pressure_term"] = pressure_term
            options = cls.Options(**given)
        self.spec = SystemSpec.check(
            domain, smoothing_length, groups, gravity, wall_restitution, obstacles, particle_spacing
        )
        if cls.needs_spacing and particle_spacing is None:
            raise ValueError(f"scheme {scheme!r} needs the particle_spacing")
        self.scheme = cls(self.spec.groups, wall_model, options)
        self.runtime = runtime.current()
        self._pending = PendingParticles(self.spec)
        self._device: DeviceState | None = None
        self._masses = np.array(
            [np.nan if g.particle_mass is None else g.particle_mass for g in self.spec.groups]
        )
        self._laplacian_scale: float | None = None
        self._release = None  # hands the device state back for reuse when the system goes
        self._limit = None  # (device state, its stable step)

    @property
    def read(self) -> Readout:
        """The readers and diagnostics of the built system (:mod:`taichi_sph.core.readout`)."""
        return Readout(self._ready(), self.spec, self.scheme, self._masses)

    groups = property(lambda self: list(self.spec.groups), doc="The groups, in index order.")
    obstacles = property(lambda self: list(self.spec.obstacles), doc="The obstacles.")
    smoothing_length = property(lambda self: self.spec.h, doc="``h`` (m).")
    gravity = property(lambda self: self.spec.gravity.copy(), doc="``g`` (2,) in m/s^2.")
    wall_restitution = property(lambda self: self.spec.restitution, doc="Kept at a bounce.")
    wall_model = property(lambda self: self.scheme.wall_model, doc="How the walls act.")
    solutes = property(lambda self: self.spec.solutes, doc="Whether there are solutes.")
    solids = property(lambda self: self.spec.solids, doc="Whether a group is solid.")

    def group_index(self, group: LiquidGroup | str | int) -> int:
        """Index of ``group`` given as the object, its name or its index."""
        return self.spec.group_index(group)

    # -- building -----------------------------------------------------------------------------

    def add_particles(
        self,
        group: LiquidGroup | str | int,
        positions: np.ndarray,
        velocities: np.ndarray | None = None,
        concentrations: np.ndarray | float | None = None,
    ) -> np.ndarray:
        """Add particles of ``group`` at ``positions`` (M, 2) with ``velocities`` (M, 2) or rest,
        and ``concentrations`` (M,) or one value (default: the group's ``concentration``; a
        solid group's particles start whole and hold no concentration).

        Returns their stable ids (M,). Positions must be finite and lie inside the domain and
        outside every box obstacle; anything else is a ``ValueError``.
        """
        g = self.group_index(group)
        if self._device is not None:  # a built system grows: its particles go back first
            host = {k: self._device.arrays()[k] for k in ("x", "v", "group")}
            self._pending.put_back({**host, "solute": self.read.solute_column()})
            self._release()  # the device state, for a system of its old size
            self._device = None
        return self._pending.add(g, positions, velocities, concentrations)

    def _ready(self) -> DeviceState:
        """The device state, built from the pending particles on first use."""
        if self._device is None:
            self._device, self._masses, self._laplacian_scale = build_device(
                self.spec, self.scheme, self._pending.take(), self._masses, self._laplacian_scale
            )
            self._release = weakref.finalize(self, release, self._device)
        return self._device

    # -- the method's four phases, and a whole step -----------------------------------------

    def rebuild_hash(self) -> None:
        """Sort the particles into the spatial hash if they moved since the last sort (the
        first thing :meth:`compute_density` does; public so that it can be timed alone)."""
        self._ready().rebuild_hash()

    def compute_density(self) -> None:
        """Phase 1: rebuild the spatial hash if particles moved, then every ``rho_i``."""
        self._ready().run_phase(stepping.density_phase)

    def compute_acceleration(self) -> None:
        """Phase 2: every ``a_i`` from the current densities."""
        self._ready().run_phase(stepping.acceleration_phase)

    def symplectic_euler(self, dt: float) -> None:
        """Phase 3: ``v += a dt``, then ``x += v dt`` with the new velocity (solid particles
        stay); with solutes, first their rates (on the current densities and hash), then
        ``C`` and the solids' fractions advance by ``dt``."""
        self._ready().integrate(checked_dt(dt))

    def wall_collision(self, dt: float) -> None:
        """Phase 4: collision with the obstacles, then damped reflection at the box walls
        (:mod:`taichi_sph.core.boundaries`); it sweeps the last drift, so it belongs right
        after :meth:`symplectic_euler` with the same ``dt``."""
        self._ready().collide(checked_dt(dt), self.spec.restitution)

    def step(self, dt: float, check: bool = True) -> None:
        """One time step of ``dt`` seconds in one kernel launch
        (:func:`~taichi_sph.core.stepping.advance`; for Mueller 2003 the same results as the
        four phase methods in turn). ``dt`` must be finite and positive and, unless
        ``check=False``, within :meth:`stable_step`; else ``ValueError``."""
        dt = checked_dt(dt, self.stable_step() if check else None)
        self._ready().step(dt, self.spec.restitution)

    def stable_step(self) -> StepLimit:
        """The scheme's stable time step for these groups, ``h`` and gravity (and, for a
        scheme that needs them, the particles: the system is built first)."""
        device = self._ready()
        if self._limit is None or self._limit[0] is not device:
            limit = self.scheme.step_limit(self.spec.groups, self.spec.h, self.spec.gravity)
            self._limit = (device, limit)
        return self._limit[1]

    # -- saving and restoring -----------------------------------------------------------------

    def restorable(self) -> dict[str, np.ndarray]:
        """Everything :meth:`restore` needs to continue this system exactly: positions,
        velocities and the solute column (``C``, or ``phi`` for solids) by id, the scheme's
        own evolved inputs (delta-SPH's densities), the groups' masses and the solute
        Laplacian's scale."""
        arrays = self._ready().arrays()
        scale = np.nan if self._laplacian_scale is None else self._laplacian_scale
        own = {s.name for s in self.scheme.fields if s.io == "in"} - {"x", "v", "group"}
        return {
            "positions": arrays["x"].copy(),
            "velocities": arrays["v"].copy(),
            "solute": self.read.solute_column(),
            "group_masses": self._masses.copy(),
            "laplacian_scale": np.array(scale),
        } | {k: arrays[k].copy() for k in sorted(own)}

    def restore(self, saved: dict[str, np.ndarray]) -> None:
        """Continue from :meth:`restorable`'s arrays, taken from a system built the same way
        (same groups, particle count and ids). Slots are refilled in id order; since the hash
        sorts each bucket by id, the next step's order and every result are those the saved
        system would have produced. The density phase then derives what the scheme keeps
        from the state (delta-SPH's pressures and volumes, which the next step reads)."""
        device = self._ready()
        self._masses = np.asarray(saved["group_masses"], dtype=np.float64).copy()
        scale = float(saved["laplacian_scale"])
        if math.isfinite(scale):
            self._laplacian_scale = scale
        device.restore(saved, self._masses, self._laplacian_scale or 1.0, self.spec.solid_groups)
        device.run_phase(stepping.density_phase)  # what the scheme derives from the state

    # -- reading (see taichi_sph.core.readout) --------------------------------------------------

    @property
    def n_particles(self) -> int:
        """Number of particles, including those added since the last step."""
        return (self._device.n if self._device is not None else 0) + len(self._pending)

    n_slots = property(lambda self: self._ready().n_total, doc="Slots, with wall particles.")

    @property
    def particle_masses(self) -> np.ndarray:
        """Mass of one particle of each group (kg), shape (n_groups,), resolved at first use."""
        self._ready()
        return self._masses.copy()

    positions = _reader("array", "Positions (N, 2) in m, by stable id.", "x")
    velocities = _reader("array", "Velocities (N, 2) in m/s, by stable id.", "v")
    accelerations = _reader(
        "array", "Accelerations (N, 2) in m/s^2 from the last step, by id.", "a"
    )
    densities = _reader("array", "Densities (N,) in kg/m^2 from the last step, by id.", "rho")
    pressures = _reader("array", "Pressures (N,) in Pa m from the last step, by id.", "p")
    group_ids = _reader("array", "Group index of every particle (N,), by stable id.", "group")

    def liquid(self, pid: int) -> Liquid:
        """Particle ``pid`` as the method's :class:`~taichi_sph.Liquid` record."""
        return self.read.liquid(pid)

    def bytes_per_particle(self) -> float:
        """Simulation memory (state plus hash) in bytes per particle."""
        return self._ready().bytes_per_particle()

    masses = _reader(
        "masses", "Mass (N,) of every particle (kg/m), by id (see :meth:`Readout.masses`)."
    )
    concentrations = _reader(
        "concentrations", "Solute concentration ``C`` (N,) of every particle, by id."
    )
    solid_fractions = _reader(
        "solid_fractions", "Fraction ``phi`` (N,) of each particle's solid left, by id."
    )
    solid_mask = _reader("solid_mask", "True (N,) for the particles of solid groups, by id.")
    total_solute = _reader("total_solute", "Solute mass (kg per unit depth), dissolved plus solid.")
    total_mass = _reader("total_mass", "Sum of particle masses (kg per unit depth).")
    non_finite_count = _reader(
        "non_finite_count", "Particles whose position or velocity is NaN or infinite."
    )
    max_speed = _reader("max_speed", "Largest particle speed (m/s).")
    total_momentum = _reader("total_momentum", "``sum_i m_i v_i`` (2,) in kg m/s.")
    kinetic_energy = _reader("kinetic_energy", "Kinetic energy (J per unit depth).")
    potential_energy = _reader(
        "potential_energy", "Gravitational potential energy ``-sum m g.x`` (J per unit depth)."
    )
    elastic_energy = _reader(
        "elastic_energy",
        "Energy stored in the liquids' compression (J per unit depth), or None where the "
        "scheme has none (see :meth:`Readout.elastic_energy`).",
    )
    neighbour_counts = _reader(
        "neighbour_counts", "Real neighbours within the support radius, (N,) by id."
    )

    def floor_force(self) -> np.ndarray:
        """Force (2,) in N/m of the floor on the fluid, as the scheme measures it."""
        return self.read.floor_force()

    def instability(self, t: float) -> str | None:
        """Why the state is unusable at time ``t`` (s), or None when it is healthy."""
        return self.read.instability(t)

    state = property(lambda self: self._ready().state, doc="The Taichi fields (sorted by cell).")
    params = property(lambda self: self._ready().params, doc="The parameter table.")
    spatial_hash = property(lambda self: self._ready().grid, doc="The spatial hash.")
