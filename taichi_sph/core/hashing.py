"""Spatial hash rebuilt every step: counting sort of particles into hashed cells.

Space is cut into square cells of side ``cell_size``, the scheme's support radius divided by
``reach`` (the visitor of :mod:`taichi_sph.core.neighbours` reads the ``2 reach + 1`` square
cells round a particle: 3 x 3 for Mueller 2003, 5 x 5 for delta-SPH, whose smaller cells hold
fewer particles beyond the support). A cell's integer coordinates ``(cx, cy)`` (padded by
``pad = 2 reach`` cells on every side of the domain, so that the stencil of a point one support
outside stays inside the padding) give its linear id ``(cx + pad) + (cy + pad) (nx + 2 pad)``,
and its bucket is ``id & (table_size - 1)``. The table has a
power-of-two size of about ``buckets`` (2 unless the scheme asks for more) times the particle
capacity, or the number of padded cells if that is smaller, so memory grows with the number of
particles and never with the domain's size.

When every padded cell has a bucket of its own (``dense``), a row of neighbouring cells is
consecutive buckets, hence one contiguous run of sorted particles. Otherwise distinct
cells may share a bucket; the visitor then skips buckets already visited, and the distance
test rejects particles of the far cells that share a bucket, so no pair is missed or counted
twice. There is no per-cell capacity: a bucket holds any number of particles.

Rebuild (every step, one kernel launch or part of one): count particles per bucket with
atomics (:func:`count_one`; the time step does it for each particle as it finishes moving, so
the next rebuild starts counted), an exclusive prefix sum of the counts, scatter, then per
bucket its final start, its particles sorted by stable id (so results do not depend on thread
timing) and copied in bucket order into the state's buffers
(:func:`taichi_sph.core.fields.gather_slot`) for memory locality. The time step computes on
the buffers and writes each particle's next state back (:mod:`taichi_sph.core.stepping`); a
rebuild on its own adopts the buffers. Each parallel loop ends in a wait for all threads,
which on a CPU costs more than a short loop's work (PERFORMANCE.md has the figures), so the
rebuild has as few as it can: on the CPU one (the sort), with the scan and scatter as serial
loops, for up to ``SERIAL_SCAN_BUCKETS`` buckets, and three above that.
"""

import math

import taichi as ti

from .fields import ParticleState, adopt_buffers, gather_slot

MIN_TABLE_SIZE = 16
"""Smallest bucket table, so that tiny systems still get a valid power-of-two mask."""
BUCKETS = 2
"""Buckets a particle of capacity, unless the scheme asks for more (``Scheme.hash_buckets``)."""
SERIAL_SCAN_BUCKETS = 2**18
"""Largest table that the CPU scans, and whose particles it scatters, in serial loops (see
:func:`_exclusive_scan`): about where one thread's serial scan costs as much as a parallel
scan with its hand-over (PERFORMANCE.md has the measurements)."""
PAD = 2
"""Cells of padding round the domain: a query point may lie up to one cell outside (a wall
image or a wall particle), and its 3 x 3 stencil one more."""


def scan_strategy(table_size: int) -> tuple[bool, bool]:
    """How :func:`_exclusive_scan` scans a table of ``table_size`` buckets on the running
    arch: (the whole scan and the scatter in serial loops, the chunks' offsets in one serial
    loop)."""
    on_cpu = ti.lang.impl.current_cfg().arch in (ti.x64, ti.arm64)
    return on_cpu and table_size <= SERIAL_SCAN_BUCKETS, on_cpu


def _next_pow2(n: int) -> int:
    return 1 << max(0, math.ceil(math.log2(max(1, n))))


@ti.data_oriented
class SpatialHash:
    """Bucketed cell list over the domain ``lower``-``upper`` (m) for up to ``capacity``
    particles, in cells of side ``cell_size`` (m, the scheme's support radius).

    Fields: ``count[b]`` (particles counted into bucket ``b``; zero after a rebuild),
    ``start[b]`` (the first sorted slot of bucket ``b``; ``start[table_size]`` is the number of
    particles, so bucket ``b`` is the slots ``start[b] .. start[b + 1] - 1``), ``chunk_sum``
    and ``chunk_offset`` (scan scratch), and per particle ``bucket``, ``rank`` (slot within its
    bucket) and ``order`` (the old index of the particle that goes to each sorted slot).
    ``counted`` (Python) says that the counts are those of the particles' current positions,
    so that the next rebuild skips its counting loop.
    """

    def __init__(self, capacity: int, lower, upper, cell_size: float, reach=1, buckets=BUCKETS):
        if not cell_size > 0:
            raise ValueError(f"cell_size must be > 0, got {cell_size!r}")
        self.reach = int(reach)  # cells to a support radius: the stencil is 2 reach + 1 wide
        self.pad = PAD * self.reach
        self.capacity = int(capacity)
        self.cell_size = float(cell_size)
        self.inv_cell = 1.0 / self.cell_size
        self.x0 = float(lower[0])
        self.y0 = float(lower[1])
        self.nx = int(math.floor((upper[0] - lower[0]) * self.inv_cell)) + 1
        self.ny = int(math.floor((upper[1] - lower[1]) * self.inv_cell)) + 1
        padded_cells = (self.nx + 2 * self.pad) * (self.ny + 2 * self.pad)
        self.table_size = self.table_size_for(
            self.capacity, lower, upper, self.cell_size, self.reach, buckets
        )
        self.mask = self.table_size - 1
        self.dense = padded_cells <= self.table_size
        self.chunk = _next_pow2(math.isqrt(self.table_size))
        self.n_chunks = self.table_size // self.chunk
        self.serial_scan, self.serial_offsets = scan_strategy(self.table_size)
        self.counted = False
        self.count = ti.field(ti.i32)
        self.start = ti.field(ti.i32)
        self.chunk_sum = ti.field(ti.i32)
        self.chunk_offset = ti.field(ti.i32)
        self.bucket = ti.field(ti.i32)
        self.rank = ti.field(ti.i32)
        self.order = ti.field(ti.i32)
        builder = ti.FieldsBuilder()
        builder.dense(ti.i, self.table_size).place(self.count)
        builder.dense(ti.i, self.table_size + 1).place(self.start)
        builder.dense(ti.i, self.n_chunks).place(self.chunk_sum, self.chunk_offset)
        builder.dense(ti.i, self.capacity).place(self.bucket, self.rank, self.order)
        self._tree = builder.finalize()

    @staticmethod
    def table_size_for(capacity: int, lower, upper, cell_size, reach=1, buckets=BUCKETS) -> int:
        """Buckets of the table: a power of two of about ``buckets`` times the capacity, or
        the padded cells' count if that is smaller."""
        inv_cell = 1.0 / float(cell_size)
        nx = int(math.floor((upper[0] - lower[0]) * inv_cell)) + 1
        ny = int(math.floor((upper[1] - lower[1]) * inv_cell)) + 1
        pad = PAD * reach
        padded_cells = (nx + 2 * pad) * (ny + 2 * pad)
        return _next_pow2(max(MIN_TABLE_SIZE, min(buckets * int(capacity), padded_cells)))

    def destroy(self) -> None:
        """Free the hash's memory."""
        self._tree.destroy()

    def bytes_per_particle(self) -> float:
        """Hash memory in bytes per particle of capacity."""
        total = 4 * (2 * self.table_size + 1 + 2 * self.n_chunks + 3 * self.capacity)
        return total / max(1, self.capacity)

    @ti.func
    def cell_of(self, x):
        """Integer cell coordinates of position ``x``."""
        origin = ti.Vector([self.x0, self.y0])
        return ti.floor((x - origin) * self.inv_cell, ti.i32)

    @ti.func
    def bucket_of(self, c):
        """Bucket of the cell with integer coordinates ``c`` (any cell, even outside)."""
        return ((c[0] + self.pad) + (c[1] + self.pad) * (self.nx + 2 * self.pad)) & self.mask

    def count_particles(self, state: ParticleState, n: int) -> None:
        """Count the ``n`` live particles into their buckets, unless they are counted."""
        if n > 0 and not self.counted:
            _count(self, state, n)
        self.counted = True

    def discard_counts(self) -> None:
        """Forget counts that the particles' positions no longer match (they moved)."""
        if self.counted:
            _clear_counts(self)
        self.counted = False

    def rebuild(self, state: ParticleState, n: int) -> None:
        """Sort the ``n`` live particles of ``state`` by bucket and reorder their data."""
        self.count_particles(state, n)
        if n > 0:
            _rebuild(self, state, n)
        self.counted = False


@ti.func
def sort_into_buffers(grid: ti.template(), state: ti.template(), n, derived: ti.template()):
    """Sort the ``n`` particles, already counted (:func:`count_one`), into the buffers: scan,
    scatter, then sort each bucket by id and gather its particles into the ``*_buf`` fields
    (their density and acceleration too when ``derived``). Leaves the counts at zero."""
    _exclusive_scan(grid, n)
    _scatter(grid, n)
    _sort_and_gather(grid, state, derived)


@ti.func
def rebuild_hash(grid: ti.template(), state: ti.template(), n):
    """The rebuild of counted particles as parallel loops, for kernels to include: sort them
    into the buffers with their density and acceleration, then adopt the buffers."""
    sort_into_buffers(grid, state, n, True)
    adopt_buffers(state, n)


@ti.kernel
def _rebuild(grid: ti.template(), state: ti.template(), n: ti.i32):
    rebuild_hash(grid, state, n)


@ti.kernel
def _count(grid: ti.template(), state: ti.template(), n: ti.i32):
    for i in range(n):
        count_one(grid, state, i)


@ti.kernel
def _clear_counts(grid: ti.template()):
    for b in range(grid.table_size):
        grid.count[b] = 0


@ti.func
def count_one(grid: ti.template(), state: ti.template(), i):
    """Count particle ``i`` into the bucket of ``state.x[i]``: its bucket, and its rank among
    the particles counted there so far."""
    b = grid.bucket_of(grid.cell_of(state.x[i]))
    grid.bucket[i] = b
    grid.rank[i] = ti.atomic_add(grid.count[b], 1)


@ti.func
def _exclusive_scan(grid: ti.template(), n):
    """``start[b]`` = the particles counted into the buckets before ``b`` (final only through
    :func:`_first_slot`), in as few parallel loops as the table's size makes worthwhile.

    A serial loop runs on the launching thread, with none of the hand-over to the worker
    threads (and wake-up of an idle core) that each parallel loop costs on the CPU, but one
    bucket at a time. So on the CPU a table of up to ``SERIAL_SCAN_BUCKETS`` is scanned
    in one serial loop (and its particles scattered in another, :func:`_scatter`); a larger
    one by a parallel scan within each chunk of buckets, then one serial loop over the chunks'
    totals (about the square root of the table's size of them) for their offsets, kept in
    ``chunk_offset``. On a GPU each chunk adds up the totals of the chunks before it in
    parallel (half the table's size of reads in all), rather than one thread's chain of
    dependent memory reads."""
    if ti.static(grid.serial_scan):
        running = 0
        ti.loop_config(serialize=True)
        for k in range(grid.table_size):
            grid.start[k] = running
            running += grid.count[k]
    else:
        for c in range(grid.n_chunks):
            running = 0
            for k in range(c * grid.chunk, (c + 1) * grid.chunk):
                grid.start[k] = running
                running += grid.count[k]
            grid.chunk_sum[c] = running
        if ti.static(grid.serial_offsets):
            grid.chunk_offset[0] = 0
            ti.loop_config(serialize=True)
            for c in range(1, grid.n_chunks):
                grid.chunk_offset[c] = grid.chunk_offset[c - 1] + grid.chunk_sum[c - 1]
        else:
            for c in range(grid.n_chunks):
                offset = 0
                for earlier in range(c):
                    offset += grid.chunk_sum[earlier]
                grid.chunk_offset[c] = offset
    grid.start[grid.table_size] = n


@ti.func
def _first_slot(grid: ti.template(), b):
    """The first sorted slot of bucket ``b`` between the scan and :func:`_sort_and_gather`."""
    first = grid.start[b]
    if ti.static(not grid.serial_scan):
        first += grid.chunk_offset[b // grid.chunk]
    return first


@ti.func
def _scatter(grid: ti.template(), n):
    """``order``: the particles of each bucket in the bucket's slots (serially where the scan
    is serial)."""
    if ti.static(grid.serial_scan):
        ti.loop_config(serialize=True)
    for i in range(n):
        b = grid.bucket[i]
        grid.order[_first_slot(grid, b) + grid.rank[i]] = i


@ti.func
def _sort_and_gather(grid: ti.template(), state: ti.template(), derived: ti.template()):
    """For each bucket: its final ``start``, its count cleared for the next rebuild, its
    slots insertion-sorted by stable id (buckets hold a handful of particles), and its
    particles copied into their new slots of the buffers. Each bucket touches only its own
    entries, so the loop needs no second pass."""
    for b in range(grid.table_size):
        first = _first_slot(grid, b)
        end = first + grid.count[b]
        grid.start[b] = first
        grid.count[b] = 0
        for k in range(first + 1, end):
            moving = grid.order[k]
            key = state.pid[moving]
            m = k
            while m > first and state.pid[grid.order[m - 1]] > key:
                grid.order[m] = grid.order[m - 1]
                m -= 1
            grid.order[m] = moving
        for k in range(first, end):
            gather_slot(state, k, grid.order[k], derived)


__all__ = ["SpatialHash", "count_one", "rebuild_hash", "sort_into_buffers"]
