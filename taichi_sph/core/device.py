"""The Taichi side of a particle system: its fields, parameter table, spatial hash and
obstacles, built from host arrays with one upload and read back with one download.

A :class:`DeviceState` is made for a fixed number of particles; growing a system builds a new
one. Every change of the particles (a step, a phase, an upload) bumps :attr:`version`, and
:meth:`arrays` downloads the state at most once per version, so a run of readers costs one
kernel launch.
:mod:`taichi_sph.core.building` makes them (or reuses those of finished systems).
"""

from collections.abc import Sequence

import numpy as np

from . import stepping
from .fields import DIM, ParticleState, real_dtype
from .hashing import SpatialHash
from .liquid import LiquidGroup
from .obstacles import Obstacle, ObstacleTable
from .parameters import Parameters
from .solutes import refresh_masses


class DeviceState:
    """``n`` particles of ``groups`` (and ``n_walls`` wall particles after them, for schemes
    that have them) on the fields, stepped by ``scheme`` in the box ``lower``-``upper`` (m)
    with smoothing length ``h`` (m), ``gravity`` (m/s^2) and ``obstacles``. Kernels run over
    ``n_total`` slots; readers see the ``n`` fluid particles."""

    def __init__(
        self,
        scheme,
        groups: Sequence[LiquidGroup],
        *,
        n: int,
        h: float,
        gravity,
        lower,
        upper,
        obstacles: Sequence[Obstacle],
        n_walls: int = 0,
        constants: dict | None = None,
    ):
        self.scheme = scheme
        self.constants = dict(constants or {})
        self.compiled_with = scheme  # kept alive: Taichi's kernel cache refers to it weakly
        self.groups = list(groups)
        self.params_solid = np.array([g.solid for g in groups], dtype=bool)
        self.n = int(n)
        self.n_total = self.n + int(n_walls)
        self.h = float(h)
        self.gravity = np.asarray(gravity, dtype=np.float64)
        self.lower = np.asarray(lower, dtype=np.float64)
        self.upper = np.asarray(upper, dtype=np.float64)
        capacity = max(self.n_total, 1)
        self.params = Parameters(groups, scheme.derived_names(), scheme.constant_names)
        self.solutes = self.params.solutes
        self.state = ParticleState(capacity, solutes=self.solutes, extra=scheme.fields)
        cell = scheme.support_per_h * self.h / scheme.cells_per_support
        buckets = scheme.hash_buckets(self.solutes)
        reach = scheme.cells_per_support
        self.grid = SpatialHash(capacity, self.lower, self.upper, cell, reach, buckets)
        self.obstacles = ObstacleTable(obstacles, self.h)
        self.params.obstacles = self.obstacles  # for pair terms that look past obstacles
        self.params.dense_cells = self.grid.dense  # whether a row of cells is one run
        self.hash_current = False
        self.version = 0
        self._cache: tuple[int, dict] | None = None
        self.key: tuple = ()  # what it was built for (taichi_sph.core.building.shape_key)

    def destroy(self) -> None:
        """Free every field."""
        for part in (self.state, self.grid, self.params, self.obstacles):
            part.destroy()

    def reuse(self, scheme, groups, gravity, obstacles, constants=None) -> None:
        """Take this state (of the same shape) for another system."""
        self.scheme = scheme
        self.constants = dict(constants or {})
        self.groups = list(groups)
        self.params_solid = np.array([g.solid for g in groups], dtype=bool)
        self.gravity = np.asarray(gravity, dtype=np.float64)
        self.obstacles.load(obstacles)
        self.grid.discard_counts()
        self.changed()

    def bytes(self) -> int:
        """Memory of the fields, in bytes."""
        return int(self.bytes_per_particle() * self.state.capacity)

    # -- writing ------------------------------------------------------------------------------

    def upload(self, x, v, group, solute, solid_groups, extra=None) -> None:
        """Particles by id: positions and velocities (n_total, 2), groups (n_total,) and the
        solute column (n_total,: ``C``, or ``phi`` for the particles of the ``solid_groups``
        mask), and the scheme's own input columns ``extra`` (n_total rows each);
        accelerations start at zero."""
        capacity, n = self.state.capacity, self.n_total
        columns = {
            "x": _pad(x, capacity, (n, DIM)),
            "v": _pad(v, capacity, (n, DIM)),
            "a": np.zeros((capacity, DIM), dtype=real_dtype()),
            "group": _pad(group, capacity, (n,), dtype=np.int32),
            "pid": np.arange(capacity, dtype=np.int32),
        }
        if self.solutes:
            solid = np.asarray(solid_groups, dtype=bool)[np.asarray(group, dtype=np.int64)]
            c = np.asarray(solute, dtype=np.float64)
            columns["conc"] = _pad(np.where(solid, 0.0, c), capacity, (n,))
            columns["phi"] = _pad(np.where(solid, c, 1.0), capacity, (n,), fill=1.0)
        for name, values in (extra or {}).items():
            values = np.asarray(values)
            dtype = np.int32 if values.dtype.kind in "iub" else None
            columns[name] = _pad(values, capacity, values.shape, dtype=dtype)
        self.state.upload(columns)
        self.changed()

    def restore(self, saved: dict, masses, laplacian_scale: float, solid_groups) -> None:
        """Particles from :meth:`~taichi_sph.ParticleSystem.restorable`'s arrays (by id, the
        groups unchanged; the wall particles as they are), with the groups' ``masses`` and the
        Laplacian's scale."""
        x = np.asarray(saved["positions"])
        if x.shape != (self.n, DIM):
            raise ValueError(f"saved state has {len(x)} particles, the system {self.n}")
        every = self.arrays(walls=True)

        def joined(name: str, fluid) -> np.ndarray:  # the fluid's saved, the walls' current
            return np.concatenate([np.asarray(fluid), every[name][self.n :]])

        inputs = {s.name for s in self.state.inputs}
        own = [s.name for s in self.scheme.fields if s.name in inputs and s.name != "v"]
        extra = {k: joined(k, saved.get(k, every[k][: self.n])) for k in own}
        self.upload(
            joined("x", x),
            joined("v", saved["velocities"]),
            every["group"],
            joined("solute", saved["solute"]),
            solid_groups,
            extra,
        )
        self.load_parameters(masses, laplacian_scale)
        self.moved()

    def load_parameters(self, masses: np.ndarray, laplacian_scale: float = 1.0) -> None:
        """The groups' parameters with particle ``masses`` (G,; NaN where not resolved yet)
        and the solute Laplacian's scale, then every particle's solution mass."""
        table = {name: [getattr(g, name) for g in self.groups] for name in _group_columns()}
        table["mass"] = np.nan_to_num(np.asarray(masses, dtype=np.float64), nan=0.0)
        table.update(self.scheme.derived_columns(self.groups, self.h))
        self.params.load(
            table,
            h=self.h,
            laplacian_scale=laplacian_scale,
            gravity=self.gravity,
            lower=self.lower,
            upper=self.upper,
            **self.constants,
        )
        if self.solutes and self.n_total:
            refresh_masses(self.state, self.params, self.n_total)
        self.changed()

    def changed(self) -> None:
        """The particles moved or changed: cached arrays and the hash are stale."""
        self.version += 1
        self.hash_current = False

    # -- the hash, the steps and the phases -------------------------------------------------

    def rebuild_hash(self) -> None:
        """Sort the particles into the hash if they moved since the last sort."""
        if not self.hash_current:
            self.grid.rebuild(self.state, self.n_total)
            self.hash_current = True
            self.version += 1  # slots were reordered

    def step(self, dt: float, restitution: float) -> None:
        """One whole step (:func:`~taichi_sph.core.stepping.advance`)."""
        if self.n_total:
            self.grid.count_particles(self.state, self.n_total)
            stepping.advance(
                self.scheme,
                self.state,
                self.params,
                self.grid,
                self.obstacles,
                self.n_total,
                float(dt),
                float(restitution),
            )
            self.grid.counted = True
        self.changed()

    def run_phase(self, kernel, *args) -> None:
        """A phase kernel of :mod:`~taichi_sph.core.stepping` (density, acceleration) on the
        current hash."""
        self.rebuild_hash()
        if self.n_total:
            kernel(self.scheme, self.state, self.params, self.grid, self.n_total, *args)
        self.version += 1

    def integrate(self, dt: float) -> None:
        """Phase 3 alone (with solutes on the current hash, which their rates need)."""
        if self.solutes:
            self.rebuild_hash()
        if self.n_total:
            stepping.integration_phase(
                self.scheme, self.state, self.params, self.grid, self.n_total, float(dt)
            )
        self.moved()

    def collide(self, dt: float, restitution: float) -> None:
        """Phase 4 alone."""
        if self.n_total:
            stepping.collision_phase(
                self.state, self.params, self.obstacles, self.n_total, float(restitution), float(dt)
            )
        self.moved()

    def moved(self) -> None:
        """The particles moved other than by :meth:`step`: the hash and its counts are stale."""
        self.changed()
        self.grid.discard_counts()

    def sum_density(self) -> None:
        """Sort the particles into the hash and run the scheme's density phase, in one
        kernel launch (the counts in one more)."""
        if self.n_total:
            self.grid.count_particles(self.state, self.n_total)
            stepping.rebuild_and_sum_density(
                self.scheme, self.state, self.params, self.grid, self.n_total
            )
            self.grid.counted = False
            self.hash_current = True
        self.version += 1

    def unit_density(self) -> np.ndarray:
        """The density of every particle (by id) with a unit mass in every group: the
        sensitivity of ``rho_i`` to its group's mass, for the mass fit."""
        self.load_parameters(np.ones(len(self.groups)))
        self.sum_density()
        return self.arrays()["rho"].astype(np.float64)

    # -- reading ------------------------------------------------------------------------------

    def arrays(self, walls: bool = False) -> dict[str, np.ndarray]:
        """Every readable field by stable id (see :data:`~taichi_sph.core.fields.FIELDS`) of
        the fluid particles (and the wall particles after them with ``walls``), downloaded
        once per :attr:`version`; ``solute`` is the solute column (``C``, or ``phi`` of the
        solid particles)."""
        if self._cache is None or self._cache[0] != self.version:
            slots = self.state.download(self.n_total)
            order = np.empty(self.n_total, dtype=np.int64)
            order[slots["pid"]] = np.arange(self.n_total)
            by_id = {k: v[order] for k, v in slots.items()}
            if self.solutes:
                solid = self.params_solid[by_id["group"]]
                by_id["solute"] = np.where(solid, by_id["phi"], by_id["conc"])
            else:
                by_id["solute"] = np.zeros(self.n_total)
            self._cache = (self.version, by_id)
        every = self._cache[1]
        return every if walls else {k: v[: self.n] for k, v in every.items()}

    def bytes_per_particle(self) -> float:
        """Simulation memory (state plus hash) in bytes per particle."""
        return self.state.bytes_per_particle() + self.grid.bytes_per_particle()


def _group_columns() -> tuple[str, ...]:
    return LiquidGroup.table_columns()


def _pad(values, capacity: int, shape: tuple, fill: float = 0.0, dtype=None) -> np.ndarray:
    """``values`` of ``shape`` (n rows) padded with ``fill`` to ``capacity`` rows, as
    ``dtype`` (the running float width by default)."""
    dtype = dtype or real_dtype()
    out = np.full((capacity, *shape[1:]), fill, dtype=np.float64)
    out[: shape[0]] = np.reshape(np.asarray(values, dtype=np.float64), shape)
    return out.astype(dtype)
