"""Per-particle state on Taichi fields, declared once in :data:`FIELDS`.

Every per-particle field has ``capacity`` entries (and :data:`READ_AHEAD` more that stay
zero); entries ``0 .. n-1`` are live. The spatial
hash reorders particles by cell each step, so entry ``k`` holds the particle whose stable id
(its index in order of :meth:`ParticleSystem.add_particles`) is ``pid[k]``.

A field's ``sort`` says how the hash's counting sort treats it: ``"carry"`` fields are copied
into their ``*_buf`` twins in bucket order (and carried back after the step), ``"derived"``
ones (acceleration, density) only when the hash is rebuilt on its own, so that they keep
matching the positions; the rest are scratch that each step recomputes in sorted order. Its
``io`` says what the host exchanges with it: ``"in"`` fields are uploaded when a system is
built or restored and read back, ``"out"`` ones only read back. Everything that allocates,
copies, uploads, reads or counts the bytes of particle fields goes through this one list
(and a scheme's own :attr:`~taichi_sph.core.schemes.base.Scheme.fields`).
"""

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import taichi as ti

DIM = 2
"""Spatial dimension; loops over axes use ``ti.static(range(DIM))``."""

VECTOR, REAL, INT = "vector", "real", "int"

READ_AHEAD = 15
"""Entries every per-particle field holds past its ``capacity``, never written (zero): a
chunk of the neighbour visitor's chunked walk (:func:`~taichi_sph.core.neighbours.
for_each_candidate`) reads up to that many past a row's end, the last row's included."""


@dataclass(frozen=True)
class FieldSpec:
    """One per-particle field: its name, kind (``vector`` of ``DIM`` reals, ``real`` or
    ``int``), unit and meaning, how the sort treats it, what the host exchanges with it and
    the feature that needs it (``None``: every system; ``"solutes"``: systems with solutes)."""

    name: str
    kind: str
    doc: str
    sort: str | None = None  # "carry", "derived" or None (scratch)
    io: str | None = None  # "in", "out" or None
    feature: str | None = None


FIELDS: tuple[FieldSpec, ...] = (
    FieldSpec("x", VECTOR, "position (m)", "carry", "in"),
    FieldSpec("v", VECTOR, "velocity (m/s)", "carry", "in"),
    FieldSpec("a", VECTOR, "acceleration (m/s^2)", "derived", "in"),
    FieldSpec("rho", REAL, "density (kg/m^2)", "derived", "out"),
    FieldSpec("p", REAL, "pressure (Pa m)", None, "out"),
    FieldSpec("vol", REAL, "area m / rho (m^2)"),
    FieldSpec("group", INT, "index of the particle's group", "carry", "in"),
    FieldSpec("pid", INT, "stable particle id", "carry", "in"),
    FieldSpec("scratch_i32", INT, "per-particle integer results of diagnostics", None, "out"),
    FieldSpec("conc", REAL, "solute concentration C (kg/kg)", "carry", "in", "solutes"),
    FieldSpec("phi", REAL, "fraction of a solid particle left", "carry", "in", "solutes"),
    FieldSpec("rate", REAL, "dC/dt or d phi/dt (1/s)", None, "out", "solutes"),
    FieldSpec("flux_scale", REAL, "a solid's flux scale in this step", feature="solutes"),
    FieldSpec("mass", REAL, "particle mass m (1 + beta C) (kg/m)", "carry", "out", "solutes"),
)
"""Every per-particle field of every system; a scheme adds its own."""

INTERLEAVED = {
    "solutes": ("conc", "phi", "conc_buf", "phi_buf", "rate", "flux_scale", "mass", "mass_buf")
}
"""Fields stored interleaved in one block (an array of structures), placed before the others:
the layout the Mueller 2003 scheme's pinned bits were taken with (the compiler's fast-math
float arithmetic follows the order in which a kernel's loads appear). Every other field is an
array of its own (a structure of arrays: a neighbour loop reads a few fields of many
particles)."""


def real_dtype() -> type:
    """The numpy float type of the running Taichi float width."""
    return np.float64 if ti.lang.impl.get_runtime().default_fp == ti.f64 else np.float32


def _new_field(kind: str):
    if kind == VECTOR:
        return ti.Vector.field(DIM, float)
    return ti.field(ti.i32 if kind == INT else float)


@ti.data_oriented
class ParticleState:
    """The dynamic per-particle fields of :data:`FIELDS` (those of the features in use) plus a
    scheme's ``extra`` ones, one array per field (structure of arrays: a neighbour loop reads
    a few fields of many particles), each with a ``*_buf`` twin when the sort moves it.
    ``sorted`` (a :class:`SortedView`) is the state as seen through the twins, which the time
    step computes on. ``vector_sum`` (0-D) carries vector results of reductions: a kernel's
    return type is fixed before ``init`` chooses the float width.
    """

    def __init__(self, capacity: int, solutes: bool = False, extra: Sequence[FieldSpec] = ()):
        self.capacity = int(capacity)
        self.solutes = bool(solutes)
        features = {None, "solutes"} if solutes else {None}
        own = {s.name: s for s in extra}  # a scheme's field replaces the common one of its name
        common = tuple(own.pop(s.name, s) for s in FIELDS if s.feature in features)
        self.specs = common + tuple(own.values())
        self.has_walls = "kind" in {s.name for s in self.specs}
        self.vector_sum = ti.Vector.field(DIM, float)
        builder = ti.FieldsBuilder()
        builder.place(self.vector_sum)
        for spec in self.specs:
            for name in [spec.name] + ([spec.name + "_buf"] if spec.sort else []):
                setattr(self, name, _new_field(spec.kind))
        blocked = set()
        for feature, names in INTERLEAVED.items():
            if feature in features:
                block = builder.dense(ti.i, self.capacity + READ_AHEAD)
                block.place(*(getattr(self, n) for n in names))
                blocked.update(names)
        for spec in self.specs:
            for name in [spec.name] + ([spec.name + "_buf"] if spec.sort else []):
                if name not in blocked:
                    builder.dense(ti.i, self.capacity + READ_AHEAD).place(getattr(self, name))
        self._tree = builder.finalize()
        for spec in self.specs:  # the own fields under a second name, which the view keeps
            if spec.sort == "carry":
                setattr(self, spec.name + "_live", getattr(self, spec.name))
        self.carried = self._pairs("carry")
        self.derived = self._pairs("derived")
        self.inputs = tuple(s for s in self.specs if s.io == "in")
        self.outputs = tuple(s for s in self.specs if s.io)
        self.inputs_real, self.inputs_int = self._columns(self.inputs)
        self.outputs_real, self.outputs_int = self._columns(self.outputs)
        self.sorted = SortedView(self)

    def _pairs(self, sort: str) -> tuple:
        """``(field, twin)`` of every field the sort treats as ``sort``."""
        names = [s.name for s in self.specs if s.sort == sort]
        return tuple((getattr(self, n), getattr(self, n + "_buf")) for n in names)

    def _columns(self, specs) -> tuple[tuple, tuple]:
        """``(field, first column, width)`` of ``specs`` in a host table of reals (vectors
        take ``DIM`` columns) and in one of ints."""
        tables: dict[bool, list] = {False: [], True: []}
        widths = {False: 0, True: 0}
        for s in specs:
            is_int = s.kind == INT
            width = DIM if s.kind == VECTOR else 1
            tables[is_int].append((getattr(self, s.name), widths[is_int], width))
            widths[is_int] += width
        return tuple(tables[False]), tuple(tables[True])

    def destroy(self) -> None:
        """Free the fields' memory; the state must not be used afterwards."""
        self._tree.destroy()

    def bytes_per_particle(self) -> int:
        """Memory of all per-particle fields, in bytes per particle of capacity."""
        real = np.dtype(real_dtype()).itemsize
        size = {VECTOR: DIM * real, REAL: real, INT: 4}
        return sum(size[s.kind] * (2 if s.sort else 1) for s in self.specs)

    def upload(self, columns: dict[str, np.ndarray]) -> None:
        """Write the ``"in"`` fields from host arrays of ``capacity`` rows (``(capacity,
        DIM)`` for vectors), in one kernel launch."""
        reals = [np.reshape(columns[s.name], (self.capacity, -1)) for s in self.inputs]
        real = real_dtype()
        ints = [r for r, s in zip(reals, self.inputs, strict=True) if s.kind == INT]
        reals = [r for r, s in zip(reals, self.inputs, strict=True) if s.kind != INT]
        _upload(self, _table(reals, self.capacity, real), _table(ints, self.capacity, np.int32))

    def download(self, n: int) -> dict[str, np.ndarray]:
        """The ``"in"`` and ``"out"`` fields' first ``n`` entries (in slot order), in one
        kernel launch."""
        width = sum(w for _, _, w in self.outputs_real)
        reals = np.zeros((n, max(1, width)), dtype=real_dtype())
        ints = np.zeros((n, max(1, len(self.outputs_int))), dtype=np.int32)
        if n:
            _download(self, reals, ints, n)
        out, col = {}, {False: 0, True: 0}
        for s in self.outputs:
            is_int = s.kind == INT
            table, width = (ints, 1) if is_int else (reals, DIM if s.kind == VECTOR else 1)
            first = col[is_int]
            out[s.name] = table[:, first : first + width] if width > 1 else table[:, first]
            col[is_int] += width
        return out


def _table(columns: list[np.ndarray], rows: int, dtype) -> np.ndarray:
    if not columns:
        return np.zeros((rows, 1), dtype)
    return np.ascontiguousarray(np.concatenate(columns, axis=1).astype(dtype))


@ti.kernel
def _upload(state: ti.template(), reals: ti.types.ndarray(), ints: ti.types.ndarray()):
    for i in range(state.capacity):
        for fld, col, width in ti.static(state.inputs_real):
            if ti.static(width > 1):
                for d in ti.static(range(width)):
                    fld[i][d] = reals[i, col + d]
            else:
                fld[i] = reals[i, col]
        for fld, col, _ in ti.static(state.inputs_int):
            fld[i] = ints[i, col]


@ti.kernel
def _download(state: ti.template(), reals: ti.types.ndarray(), ints: ti.types.ndarray(), n: ti.i32):
    for i in range(n):
        for fld, col, width in ti.static(state.outputs_real):
            if ti.static(width > 1):
                for d in ti.static(range(width)):
                    reals[i, col + d] = fld[i][d]
            else:
                reals[i, col] = fld[i]
        for fld, col, _ in ti.static(state.outputs_int):
            ints[i, col] = fld[i]


@ti.data_oriented
class SortedView:
    """The state as the time step computes on it: the carried fields are the ``*_buf``
    twins, into which the spatial hash has just copied the particles in bucket order
    (:func:`taichi_sph.core.hashing.sort_into_buffers`); everything else (``a``, ``rho``,
    ``p``, ``vol``, ``rate``, ...) is the state's own field, and so are the carried fields
    under their ``*_live`` names (what a loop after the particles were carried back reads).
    Kernels take it wherever they take a :class:`ParticleState`."""

    def __init__(self, state: ParticleState):
        self.__dict__.update(
            {k: v for k, v in vars(state).items() if not k.startswith("_") and k != "sorted"}
        )
        for spec in state.specs:
            if spec.sort == "carry":
                setattr(self, spec.name, getattr(state, spec.name + "_buf"))


FLUID, WALL = 0, 1
"""Values of a scheme's ``kind`` field: a fluid particle, or a fixed wall particle."""


@ti.func
def is_fluid(state: ti.template(), i):
    """Whether slot ``i`` holds a fluid particle (always, for schemes without wall
    particles)."""
    fluid = True
    if ti.static(state.has_walls):
        fluid = state.kind[i] == FLUID
    return fluid


@ti.func
def gather_slot(state: ti.template(), k, old, derived: ti.template()):
    """Copy entry ``old`` into slot ``k`` of the buffers (the derived fields too when
    ``derived``: a rebuild on its own keeps them matching the positions)."""
    for fld, twin in ti.static(state.carried):
        twin[k] = fld[old]
    if ti.static(derived):
        for fld, twin in ti.static(state.derived):
            twin[k] = fld[old]


@ti.func
def carry_slot(state: ti.template(), k):
    """Slot ``k`` of the buffers back into the state's own carried fields."""
    for fld, twin in ti.static(state.carried):
        fld[k] = twin[k]


@ti.func
def adopt_buffers(state: ti.template(), n):
    """After a rebuild on its own: the buffers' first ``n`` entries (derived fields too)
    become the live ones."""
    for k in range(n):
        carry_slot(state, k)
        for fld, twin in ti.static(state.derived):
            fld[k] = twin[k]
