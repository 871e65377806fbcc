"""The static parameters kernels read: a per-group table and the system's constants.

Per group (index ``g``): every numeric parameter of :class:`~taichi_sph.LiquidGroup` under its
own name (``params.reference_density[g]``, ``params.bulk_modulus[g]``, ``params.solid[g]``
as 0 or 1, ...), the particle ``mass`` (kg, fitted or given) and the columns a scheme derives
from the groups (:meth:`~taichi_sph.core.schemes.base.Scheme.derived_columns`). Constants:
the smoothing length ``h`` (m), ``gravity`` (m/s^2), the box ``lower`` and ``upper`` (m) and
the solute Laplacian's ``laplacian_scale``; ``obstacles``, the system's
:class:`~taichi_sph.core.obstacles.ObstacleTable` (set by its device state), for pair terms
that must not see through an obstacle (:mod:`taichi_sph.core.sight`), and ``dense_cells``,
whether the system's spatial hash is dense (set by its device state), for the neighbour
visitor's chunked walk. ``n_groups``, ``solutes`` and ``solids`` are fixed at construction
and compiled in. Everything is written
by :meth:`Parameters.load` in one kernel launch.
"""

from collections.abc import Sequence

import numpy as np
import taichi as ti

from .fields import DIM, real_dtype
from .liquid import LiquidGroup

SCALARS = (("h", 1), ("gravity", DIM), ("lower", DIM), ("upper", DIM), ("laplacian_scale", 1))
"""The constants and their widths, in the order :meth:`Parameters.load` packs them."""
MECHANICS = ("mass", "reference_density", "bulk_modulus")
"""Columns stored together with the scheme's derived ones (one interleaved block)."""
SOLUTE_COLUMNS = ("diffusivity", "solutal_expansion", "solid", "saturation", "dissolution_rate")
"""Columns stored together in a second block. The blocks, their order and the constants'
order are the layout the Mueller 2003 scheme's pinned bits were taken with: the compiler's
float arithmetic in fast-math mode follows the order in which a kernel's loads appear."""


@ti.data_oriented
class Parameters:
    """The per-group table and the constants (see the module text); ``derived`` names the
    scheme's extra per-group columns and ``ints`` the columns held as integers."""

    def __init__(self, groups: Sequence[LiquidGroup], derived: Sequence[str] = (), constants=()):
        self.n_groups = len(groups)
        self.solids = any(g.solid for g in groups)
        self.solutes = self.solids or any(g.has_solutes for g in groups)
        self.dense_cells = False  # set by the device state from its spatial hash
        first = (*MECHANICS, *derived)
        rest = [n for n in LiquidGroup.table_columns() if n not in (*first, *SOLUTE_COLUMNS)]
        blocks = (first, SOLUTE_COLUMNS, tuple(rest))
        self.columns = tuple(n for block in blocks for n in block)
        fields = LiquidGroup.model_fields
        self.ints = tuple(n for n in self.columns if n in fields and fields[n].annotation is bool)
        builder = ti.FieldsBuilder()
        for block in blocks:
            for name in block:
                setattr(self, name, ti.field(ti.i32 if name in self.ints else float))
            builder.dense(ti.i, self.n_groups).place(*(getattr(self, n) for n in block))
        self.scalars = (*SCALARS, *((name, 1) for name in constants))
        for name, width in self.scalars:
            setattr(self, name, ti.field(float) if width == 1 else ti.Vector.field(width, float))
        builder.place(*(getattr(self, n) for n, _ in self.scalars))
        self._tree = builder.finalize()
        reals = [n for n in self.columns if n not in self.ints]
        self.real_table = tuple((getattr(self, n), row) for row, n in enumerate(reals))
        self.int_table = tuple((getattr(self, n), row) for row, n in enumerate(self.ints))
        offsets = np.cumsum([0] + [w for _, w in self.scalars])
        self.scalar_table = tuple(
            (getattr(self, n), int(at), w)
            for (n, w), at in zip(self.scalars, offsets, strict=False)
        )

    def destroy(self) -> None:
        """Free the parameter fields."""
        self._tree.destroy()

    def load(self, table: dict[str, Sequence[float]], **constants) -> None:
        """Write every column (``table[name]``: one value per group) and every constant
        (those of :data:`SCALARS`, ``h=...``, ``gravity=(gx, gy)``, ..., and the scheme's), in
        one kernel launch."""
        real = real_dtype()
        reals = [np.asarray(table[n], dtype=np.float64) for n in self.columns if n not in self.ints]
        ints = [np.asarray(table[n]) for n in self.ints]
        flat = np.concatenate(
            [np.ravel(np.asarray(constants[n], dtype=np.float64)) for n, _ in self.scalars]
        )
        _load(
            self,
            _rows(reals, self.n_groups, real),
            _rows(ints, self.n_groups, np.int32),
            np.ascontiguousarray(flat.astype(real)),
        )


def _rows(columns, n_groups: int, dtype) -> np.ndarray:
    if not columns:
        return np.zeros((1, n_groups), dtype)
    return np.ascontiguousarray(np.stack(columns).astype(dtype))


@ti.kernel
def _load(
    params: ti.template(),
    reals: ti.types.ndarray(),
    ints: ti.types.ndarray(),
    constants: ti.types.ndarray(),
):
    for g in range(params.n_groups):
        for fld, row in ti.static(params.real_table):
            fld[g] = reals[row, g]
        for fld, row in ti.static(params.int_table):
            fld[g] = ints[row, g]
    for fld, at, width in ti.static(params.scalar_table):
        if ti.static(width == 1):
            fld[None] = constants[at]
        else:
            for d in ti.static(range(width)):
                fld[None][d] = constants[at + d]


@ti.func
def particle_mass(state: ti.template(), params: ti.template(), j):
    """Mass of particle ``j``: its group's ``m``; with solutes ``m (1 + beta C_j)``, so that a
    particle keeps its volume while its density follows ``rho_0 (1 + beta C)`` and brine is
    heavier than water (see :mod:`taichi_sph.core.solutes`)."""
    m = params.mass[0]
    if ti.static(params.solutes):
        m = state.mass[j]  # kept up to date by taichi_sph.core.solutes.advance_one
    elif ti.static(params.n_groups > 1):
        m = params.mass[state.group[j]]
    return m


@ti.func
def harmonic_mean(a, b):
    """``2 a b / (a + b)``, zero when both are zero: the series rule for a coefficient
    (viscosity, diffusivity) between two materials."""
    out = ti.cast(0.0, float)
    if a + b > 0:
        out = 2.0 * a * b / (a + b)
    return out
