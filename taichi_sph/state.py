"""Particle state on Taichi fields: per-particle arrays and the per-group parameter table.

Every per-particle field has ``capacity`` entries; entries ``0 .. n-1`` are live. The spatial
hash reorders particles by cell each step, so entry ``k`` holds the particle whose stable id
(its index in order of :meth:`ParticleSystem.add_particles`) is ``pid[k]``.
"""

import numpy as np
import taichi as ti

DIM = 2
"""Spatial dimension; loops over axes use ``ti.static(range(DIM))``."""


@ti.data_oriented
class ParticleState:
    """Dynamic per-particle fields.

    ``x``, ``v``, ``a``: position (m), velocity (m/s), acceleration (m/s^2), vectors of ``DIM``.
    ``rho``: density (kg/m^2). ``group``: index into the :class:`GroupTable` (i32).
    ``pid``: stable particle id (i32). ``p`` (pressure, Pa m) and ``vol`` (``m / rho``, the
    particle's area, m^2) are scratch that the acceleration derives from ``rho`` before its
    pair sum, so they are not reordered. The ``*_buf`` twins are where the spatial hash puts
    the particles in bucket order; ``sorted`` (a :class:`SortedView`) is the state as seen
    through them, which the time step computes on. ``scratch_i32`` holds per-particle integer
    results of diagnostics (neighbour counts) and ``vector_sum`` (0-D) their vector sums: a
    kernel's return type is fixed before ``init`` chooses the float width, so vector results
    go through a field of the right width.
    """

    def __init__(self, capacity: int, solutes: bool = False):
        self.capacity = int(capacity)
        self.solutes = bool(solutes)
        self.x = ti.Vector.field(DIM, float)
        self.v = ti.Vector.field(DIM, float)
        self.a = ti.Vector.field(DIM, float)
        self.rho = ti.field(float)
        self.p = ti.field(float)
        self.vol = ti.field(float)
        self.group = ti.field(ti.i32)
        self.pid = ti.field(ti.i32)
        self.x_buf = ti.Vector.field(DIM, float)
        self.v_buf = ti.Vector.field(DIM, float)
        self.a_buf = ti.Vector.field(DIM, float)
        self.rho_buf = ti.field(float)
        self.group_buf = ti.field(ti.i32)
        self.pid_buf = ti.field(ti.i32)
        self.scratch_i32 = ti.field(ti.i32)
        self.vector_sum = ti.Vector.field(DIM, float)
        # with solutes (:mod:`taichi_sph.solutes`): concentration, the fraction of a solid
        # particle left (1 for liquids), their rate of change, the solids' flux scale, and
        # each particle's mass m (1 + beta C) (kept per particle, updated with C)
        self.conc = ti.field(float)
        self.phi = ti.field(float)
        self.conc_buf = ti.field(float)
        self.phi_buf = ti.field(float)
        self.rate = ti.field(float)
        self.flux_scale = ti.field(float)
        self.mass = ti.field(float)
        self.mass_buf = ti.field(float)
        builder = ti.FieldsBuilder()
        builder.place(self.vector_sum)
        solute_fields = (
            self.conc,
            self.phi,
            self.conc_buf,
            self.phi_buf,
            self.rate,
            self.flux_scale,
            self.mass,
            self.mass_buf,
        )
        builder.dense(ti.i, self.capacity if self.solutes else 1).place(*solute_fields)
        for per_particle in (
            self.x,
            self.v,
            self.a,
            self.rho,
            self.p,
            self.vol,
            self.group,
            self.pid,
            self.x_buf,
            self.v_buf,
            self.a_buf,
            self.rho_buf,
            self.group_buf,
            self.pid_buf,
            self.scratch_i32,
        ):
            # one array per field (structure of arrays): a neighbour loop reads a few
            # fields of many particles, and interleaving them all wastes cache lines
            builder.dense(ti.i, self.capacity).place(per_particle)
        self._tree = builder.finalize()
        self.sorted = SortedView(self)

    def destroy(self) -> None:
        """Free the fields' memory; the state must not be used afterwards."""
        self._tree.destroy()

    def bytes_per_particle(self) -> int:
        """Memory of all per-particle fields, in bytes per particle of capacity."""
        real = np.dtype(real_dtype()).itemsize
        reordered = 3 * DIM * real + real + 4 + 4  # x v a rho group pid
        solutes = 8 * real if self.solutes else 0  # conc phi mass, buffers, rate, scale
        return 2 * reordered + 2 * real + 4 + solutes  # with buffers, p vol, scratch_i32


REORDERED = ("x", "v", "group", "pid", "conc", "phi", "mass")
"""The per-particle fields that the spatial hash reorders, with their ``*_buf`` twins (the
last three are used only with solutes): :func:`gather_slot` and :func:`carry_slot` copy them."""


@ti.data_oriented
class SortedView:
    """The state as the time step computes on it: the reordered fields are the ``*_buf``
    twins, into which the spatial hash has just copied the particles in bucket order
    (:func:`taichi_sph.spatial_hash.sort_into_buffers`); everything else (``a``, ``rho``,
    ``p``, ``vol``, ``rate``, ``flux_scale``, ...) is the state's own field. Kernels take it
    wherever they take a :class:`ParticleState`."""

    def __init__(self, state: ParticleState):
        self.__dict__.update(
            {k: v for k, v in vars(state).items() if not k.startswith("_") and k != "sorted"}
        )
        for name in REORDERED:
            setattr(self, name, getattr(state, name + "_buf"))


@ti.func
def _copy_reordered(to: ti.template(), source: ti.template(), k, old):
    """The :data:`REORDERED` fields of entry ``old`` of ``source`` into slot ``k`` of ``to``
    (a state and its :class:`SortedView`, either way round)."""
    to.x[k] = source.x[old]
    to.v[k] = source.v[old]
    to.group[k] = source.group[old]
    to.pid[k] = source.pid[old]
    if ti.static(to.solutes):
        to.conc[k] = source.conc[old]
        to.phi[k] = source.phi[old]
        to.mass[k] = source.mass[old]


@ti.func
def gather_slot(state: ti.template(), k, old, derived: ti.template()):
    """Copy entry ``old`` into slot ``k`` of the buffers (``a`` and ``rho`` too when
    ``derived``: a rebuild on its own keeps them matching the positions)."""
    _copy_reordered(state.sorted, state, k, old)
    if ti.static(derived):
        state.a_buf[k] = state.a[old]
        state.rho_buf[k] = state.rho[old]


@ti.func
def carry_slot(state: ti.template(), k):
    """Slot ``k`` of the buffers back into the state's own fields (the :data:`REORDERED`
    ones)."""
    _copy_reordered(state, state.sorted, k, k)


@ti.func
def adopt_buffers(state: ti.template(), n):
    """After a rebuild on its own: the buffers' first ``n`` entries (with ``a`` and ``rho``)
    become the live ones."""
    for k in range(n):
        carry_slot(state, k)
        state.a[k] = state.a_buf[k]
        state.rho[k] = state.rho_buf[k]


@ti.data_oriented
class Model:
    """Static parameters that kernels read: one entry per :class:`~taichi_sph.LiquidGroup`
    (``mass`` in kg, ``rho0`` reference density in kg/m^2, ``k`` bulk modulus in m^2/s^2,
    ``mu`` viscosity in kg/s), the smoothing length ``h`` (m), ``gravity`` (m/s^2) and the
    box walls ``lower``, ``upper`` (m). ``mirror_walls`` (fixed at construction, compiled in)
    makes the box walls act on the fluid through mirrored ghost particles (``no_slip``: the
    images move against their originals); ``consistent_pressure`` selects the opt-in pressure
    term of :mod:`taichi_sph.physics`; ``solutes`` compiles in the concentration, diffusion
    and dissolution of :mod:`taichi_sph.solutes` (per group ``diffusivity`` in m^2/s, solutal
    ``expansion``, ``solid`` flag, ``saturation`` concentration and ``dissolution`` rate in
    m^2/s); ``solids`` (which implies ``solutes``) compiles in solid groups.
    ``number_density`` (implied by several groups; needed too where the concentration changes
    a particle's mass) sums the density as ``rho_i = m_i delta_i`` (:mod:`taichi_sph.physics`).
    """

    def __init__(
        self,
        n_groups: int,
        mirror_walls: bool = False,
        no_slip: bool = False,
        consistent_pressure: bool = False,
        solutes: bool = False,
        solids: bool = False,
        number_density: bool = False,
    ):
        self.n_groups = int(n_groups)
        self.number_density = bool(number_density) or self.n_groups > 1
        self.solutes = bool(solutes) or bool(solids)
        self.solids = bool(solids)
        self.consistent_pressure = bool(consistent_pressure)
        self.mirror_walls = bool(mirror_walls)
        self.no_slip = bool(no_slip)
        self.mass = ti.field(float)
        self.rho0 = ti.field(float)
        self.k = ti.field(float)
        self.mu = ti.field(float)
        self.diffusivity = ti.field(float)
        self.expansion = ti.field(float)
        self.solid = ti.field(ti.i32)
        self.saturation = ti.field(float)
        self.dissolution = ti.field(float)
        self.laplacian_scale = ti.field(float)
        self.h = ti.field(float)
        self.gravity = ti.Vector.field(DIM, float)
        self.lower = ti.Vector.field(DIM, float)
        self.upper = ti.Vector.field(DIM, float)
        builder = ti.FieldsBuilder()
        builder.dense(ti.i, self.n_groups).place(self.mass, self.rho0, self.k, self.mu)
        builder.dense(ti.i, self.n_groups).place(
            self.diffusivity, self.expansion, self.solid, self.saturation, self.dissolution
        )
        builder.place(self.h, self.gravity, self.lower, self.upper, self.laplacian_scale)
        self._tree = builder.finalize()

    def destroy(self) -> None:
        """Free the parameter fields."""
        self._tree.destroy()

    def load(self, *, mass, rho0, k, mu, h: float, gravity, lower, upper, solutes=None) -> None:
        """Set every parameter: four arrays of shape (n_groups,), ``h``, and the vectors (2,)
        ``gravity``, ``lower`` and ``upper``; ``solutes`` maps ``diffusivity``, ``expansion``,
        ``solid``, ``saturation`` and ``dissolution`` to arrays (n_groups,)."""
        for fld, values in ((self.mass, mass), (self.rho0, rho0), (self.k, k), (self.mu, mu)):
            fld.from_numpy(np.asarray(values, dtype=np.float64).astype(real_dtype()))
        for name, values in (solutes or {}).items():
            fld = getattr(self, name)
            dtype = np.int32 if name == "solid" else real_dtype()
            fld.from_numpy(np.asarray(values, dtype=np.float64).astype(dtype))
        self.h[None] = float(h)
        self.laplacian_scale[None] = 1.0
        self.gravity[None] = [float(g) for g in gravity]
        self.lower[None] = [float(c) for c in lower]
        self.upper[None] = [float(c) for c in upper]


def real_dtype() -> type:
    """The numpy float type of the running Taichi float width."""
    return np.float64 if ti.lang.impl.get_runtime().default_fp == ti.f64 else np.float32
