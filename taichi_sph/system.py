"""The particle system: owns state, model, hash and walls, and steps them as the method says."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from . import runtime
from .allocation import FieldAllocation
from .boundaries import collide_walls
from .integrate import symplectic_euler
from .liquid import LiquidGroup
from .obstacles import Obstacle, ObstacleTable
from .physics import compute_acceleration, compute_density
from .solutes import refresh_masses
from .spatial_hash import SpatialHash
from .state import DIM, Model, ParticleState
from .stepper import fused_step

WALL_MODELS = ("reflect", "mirror", "mirror_no_slip")
"""Box-wall models: damped reflection only, or reflection plus mirrored ghost particles."""
PRESSURE_TERMS = ("method", "consistent")
"""The method's ``p_i + p_j`` pressure term, or the opt-in gradient-consistent one."""


class ParticleSystem(FieldAllocation):
    """Liquid groups in a rectangular tank, stepped by the method description's four phases.

    ``domain=((x0, y0), (x1, y1))`` is the box (m) whose walls reflect particles with
    ``wall_restitution`` ``d`` (the fraction of velocity kept at a bounce). With
    ``wall_model="mirror"`` the walls also act on the fluid through mirrored ghost particles
    (full support and free slip, see :func:`~taichi_sph.spatial_hash.for_each_ghost`); the
    reflection stays as the safety net that keeps every particle inside. ``pressure_term``
    ``"consistent"`` opts out of the method's half-gradient pressure term (see
    :mod:`taichi_sph.physics`). ``obstacles`` are fixed :class:`~taichi_sph.obstacles.Obstacle`
    segments, polylines and boxes inside the tank that particles bounce off. ``smoothing_length``
    is the interaction radius ``h`` (m); ``gravity`` is ``g`` (m/s^2).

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
        wall_model: str = "reflect",
        pressure_term: str = "method",
        obstacles: Sequence[Obstacle] = (),
    ):
        (x0, y0), (x1, y1) = domain
        self.lower = np.array([x0, y0], dtype=np.float64)
        self.upper = np.array([x1, y1], dtype=np.float64)
        if not (np.all(np.isfinite(self.lower)) and np.all(np.isfinite(self.upper))):
            raise ValueError("domain corners must be finite")
        if not np.all(self.upper > self.lower):
            raise ValueError(f"domain upper corner {tuple(self.upper)} must exceed lower corner")
        h = float(smoothing_length)
        if not (math.isfinite(h) and h > 0):
            raise ValueError(f"smoothing_length must be > 0, got {smoothing_length!r}")
        self.smoothing_length = h
        self.gravity = np.array([float(g) for g in gravity], dtype=np.float64)
        if self.gravity.shape != (DIM,) or not np.all(np.isfinite(self.gravity)):
            raise ValueError(f"gravity must be {DIM} finite numbers, got {gravity!r}")
        d = float(wall_restitution)
        if not 0.0 <= d <= 1.0:
            raise ValueError(f"wall_restitution must lie in [0, 1], got {wall_restitution!r}")
        self.wall_restitution = d
        if wall_model not in WALL_MODELS:
            raise ValueError(f"wall_model must be one of {WALL_MODELS}, got {wall_model!r}")
        self.wall_model = wall_model
        if pressure_term not in PRESSURE_TERMS:
            raise ValueError(
                f"pressure_term must be one of {PRESSURE_TERMS}, got {pressure_term!r}"
            )
        self.pressure_term = pressure_term
        self.groups = list(groups)
        if not self.groups:
            raise ValueError("a ParticleSystem needs at least one LiquidGroup")
        names = [g.name for g in self.groups]
        if len(set(names)) != len(names):
            raise ValueError(f"LiquidGroup names must be unique, got {names}")
        self._runtime = runtime.current()
        self._solid_groups = np.array([g.solid for g in self.groups], dtype=bool)
        self.solids = bool(self._solid_groups.any())
        self.solutes = self.solids or any(g.has_solutes for g in self.groups)
        if self._solid_groups.all():
            raise ValueError("a ParticleSystem needs at least one liquid (non-solid) group")
        self.obstacles = list(obstacles)
        self._obstacles = ObstacleTable(self.obstacles, h)
        self._pending_x: list[np.ndarray] = []
        self._pending_v: list[np.ndarray] = []
        self._pending_g: list[np.ndarray] = []
        self._pending_c: list[np.ndarray] = []  # concentration (C, or phi for solids)
        self._masses = np.array(
            [np.nan if g.particle_mass is None else g.particle_mass for g in self.groups]
        )
        self._n = 0
        self._state: ParticleState | None = None
        self._model: Model | None = None
        self._hash: SpatialHash | None = None
        self._hash_current = False
        self._laplacian_scale: float | None = None

    # -- building ---------------------------------------------------------------------------

    def group_index(self, group: LiquidGroup | str | int) -> int:
        """Index of ``group`` given as the object, its name or its index."""
        if isinstance(group, LiquidGroup):
            for k, g in enumerate(self.groups):
                if g is group or g == group:
                    return k
            raise ValueError(f"group {group.name!r} is not part of this system")
        if isinstance(group, str):
            for k, g in enumerate(self.groups):
                if g.name == group:
                    return k
            raise ValueError(
                f"no group named {group!r}; groups are {[g.name for g in self.groups]}"
            )
        k = int(group)
        if not 0 <= k < len(self.groups):
            raise ValueError(f"group index {k} out of range 0..{len(self.groups) - 1}")
        return k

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

        Returns their stable ids (M,). Positions must lie inside the domain.
        """
        g = self.group_index(group)
        x = np.asarray(positions, dtype=np.float64).reshape(-1, DIM)
        v = np.zeros_like(x) if velocities is None else np.asarray(velocities, dtype=np.float64)
        if v.shape != x.shape:
            raise ValueError(f"velocities shape {v.shape} does not match positions {x.shape}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(v))):
            raise ValueError("positions and velocities must be finite")
        outside = np.any((x < self.lower) | (x > self.upper), axis=1)
        if np.any(outside):
            raise ValueError(
                f"{int(outside.sum())} particle(s) lie outside the domain "
                f"{self.lower.tolist()}-{self.upper.tolist()}, e.g. {x[outside][0].tolist()}"
            )
        blocked = self._obstacles.contains(x)
        if np.any(blocked):
            raise ValueError(
                f"{int(blocked.sum())} particle(s) lie inside a box obstacle, "
                f"e.g. {x[blocked][0].tolist()}"
            )
        c = self.groups[g].concentration if concentrations is None else concentrations
        c = np.broadcast_to(np.asarray(c, dtype=np.float64), (len(x),)).copy()
        if not np.all((c >= 0) & (c <= 1)):
            raise ValueError("concentrations must lie in [0, 1]")
        if self.groups[g].solid:
            c[:] = 1.0  # the whole of each solid particle is there
        if self._state is not None:
            self._pull_back()
        first = self._n + sum(len(p) for p in self._pending_x)
        self._pending_x.append(x)
        self._pending_v.append(v)
        self._pending_g.append(np.full(len(x), g, dtype=np.int32))
        self._pending_c.append(c)
        return np.arange(first, first + len(x))

    # -- the method's four phases -----------------------------------------------------------

    def rebuild_hash(self) -> None:
        """Sort the particles into the spatial hash if they moved since the last sort (the
        first thing :meth:`compute_density` does; public so that it can be timed alone)."""
        self._ensure_ready()
        if not self._hash_current:
            self._hash.rebuild(self._state, self._n)
            self._hash_current = True

    def compute_density(self) -> None:
        """Phase 1: rebuild the spatial hash if particles moved, then every ``rho_i``."""
        self.rebuild_hash()
        if self._n:
            compute_density(self._state, self._model, self._hash, self._n)

    def compute_acceleration(self) -> None:
        """Phase 2: every ``a_i`` from the current densities."""
        self.rebuild_hash()
        if self._n:
            compute_acceleration(self._state, self._model, self._hash, self._n)

    def symplectic_euler(self, dt: float) -> None:
        """Phase 3: ``v += a dt``, then ``x += v dt`` with the new velocity (solid particles
        stay); with solutes, first their rates (:mod:`taichi_sph.solutes`, on the current
        densities and hash), then ``C`` and the solids' fractions advance by ``dt``."""
        if self.solutes:
            self.rebuild_hash()
        self._ensure_ready()
        if self._n:
            symplectic_euler(self._state, self._model, self._hash, self._n, float(dt))
        self._moved()

    def wall_collision(self, dt: float) -> None:
        """Phase 4: collision with the obstacles (:mod:`taichi_sph.obstacles`), then damped
        reflection at the box walls (:mod:`taichi_sph.boundaries`); it sweeps the last drift,
        so it belongs right after :meth:`symplectic_euler` with the same ``dt``."""
        self._ensure_ready()
        if self._n:
            collide_walls(
                self._state,
                self._model,
                self._obstacles,
                self._n,
                self.wall_restitution,
                float(dt),
            )
        self._moved()

    def _moved(self) -> None:
        """The particles moved other than by :meth:`step`: the hash and its counts are stale."""
        self._hash_current = False
        if self._hash is not None:
            self._hash.discard_counts()

    def step(self, dt: float) -> None:
        """One time step of ``dt`` seconds: the four phases in the method's order, in one
        kernel launch (:func:`~taichi_sph.stepper.fused_step`; the same results as calling
        the four phase methods in turn). The step counts the particles into the hash at their
        new positions, so the next one has one loop less (counted here if they are not)."""
        self._ensure_ready()
        if self._n:
            self._hash.count_particles(self._state, self._n)
            fused_step(
                self._state,
                self._model,
                self._hash,
                self._obstacles,
                self._n,
                float(dt),
                self.wall_restitution,
            )
            self._hash.counted = True
        self._hash_current = False

    def restorable(self) -> dict[str, np.ndarray]:
        """Everything :meth:`restore` needs to continue this system exactly: positions,
        velocities and the solute column (``C``, or ``phi`` for solids) by id, the groups'
        masses and the solute Laplacian's scale."""
        self._ensure_ready()
        return {
            "positions": self.positions(),
            "velocities": self.velocities(),
            "solute": self._solute_column(),
            "group_masses": self._masses.copy(),
            "laplacian_scale": np.array(
                np.nan if self._laplacian_scale is None else self._laplacian_scale
            ),
        }

    def restore(self, saved: dict[str, np.ndarray]) -> None:
        """Continue from :meth:`restorable`'s arrays, taken from a system built the same way
        (same groups, particle count and ids). Slots are refilled in id order; since the hash
        sorts each bucket by id, the next step's order and every result are those the saved
        system would have produced."""
        self._ensure_ready()
        x = np.asarray(saved["positions"])
        if x.shape != (self._n, DIM):
            raise ValueError(f"saved state has {len(x)} particles, the system {self._n}")
        groups = self.group_ids()
        real = np.float64 if self._runtime.precision == "f64" else np.float32
        pad = ((0, self._state.capacity - self._n), (0, 0))
        self._masses = np.asarray(saved["group_masses"], dtype=np.float64).copy()
        self._load_parameters(np.nan_to_num(self._masses, nan=0.0))
        scale = float(saved["laplacian_scale"])
        if math.isfinite(scale):
            self._laplacian_scale = scale
            self._model.laplacian_scale[None] = scale
        self._state.x.from_numpy(np.pad(x, pad).astype(real))
        self._state.v.from_numpy(np.pad(np.asarray(saved["velocities"]), pad).astype(real))
        self._state.group.from_numpy(np.pad(groups, pad[0]).astype(np.int32))
        self._state.pid.from_numpy(np.arange(self._state.capacity, dtype=np.int32))
        if self.solutes:
            c = np.asarray(saved["solute"])
            solid = self._solid_groups[groups]
            self._state.conc.from_numpy(np.pad(np.where(solid, 0.0, c), pad[0]).astype(real))
            phi = np.pad(np.where(solid, c, 1.0), pad[0], constant_values=1.0).astype(real)
            self._state.phi.from_numpy(phi)
            refresh_masses(self._state, self._model, self._n)
        self._moved()
