"""Spatial hash rebuilt every step: counting sort of particles into hashed cells.

Space is cut into square cells of side ``cell_size >= h``. A cell's integer coordinates
``(cx, cy)`` (padded by ``PAD = 2`` cells on every side of the domain, so that the stencil of
a wall image one cell outside stays inside the padding) give its linear id
``(cx + 2) + (cy + 2) (nx + 4)``, and its bucket is ``id & (table_size - 1)``. The table has a
power-of-two size of about twice the particle capacity, or the number of padded cells if that
is smaller, so memory grows with the number of particles and never with the domain's size.

When every padded cell has a bucket of its own (``dense``), a row of three neighbouring cells
is three consecutive buckets, hence one contiguous run of sorted particles. Otherwise distinct
cells may share a bucket; the visitor then skips buckets already visited, and the distance test
``r < h`` rejects particles of the far cells that share a bucket, so no pair is missed or
counted twice. There is no per-cell capacity: a bucket holds any number of particles.

Rebuild (every step, one kernel launch or part of one): count particles per bucket with
atomics, exclusive prefix sum (which also clears the counts for the next rebuild: bucket ``b``
ends where ``b + 1`` starts), scatter, sort each bucket by stable particle id (so results do
not depend on thread timing), then reorder all particle data by bucket
(:func:`taichi_sph.state.gather_slot`) for memory locality. Each of those is one parallel
loop, and every loop ends in a wait for all threads, so the rebuild has as few as it can.
"""

import math

import taichi as ti

from .state import DIM, ParticleState, adopt_buffers, gather_slot

MIN_TABLE_SIZE = 16
"""Smallest bucket table, so that tiny systems still get a valid power-of-two mask."""
PAD = 2
"""Cells of padding round the domain: a query point may lie up to one cell outside (a wall
image), and its 3 x 3 stencil one more."""


def _next_pow2(n: int) -> int:
    return 1 << max(0, math.ceil(math.log2(max(1, n))))


@ti.data_oriented
class SpatialHash:
    """Bucketed cell list over the domain ``lower``-``upper`` (m) for up to ``capacity`` particles.

    Fields: ``count[b]`` (particles per bucket while counting; zero between rebuilds),
    ``start[b]`` (the first sorted slot of bucket ``b``; ``start[table_size]`` is the number of
    particles, so bucket ``b`` is the slots ``start[b] .. start[b + 1] - 1``), ``chunk_sum``
    (scan scratch), and per particle ``bucket``, ``rank`` (slot within its bucket) and ``order``
    (the old index of the particle that goes to each sorted slot).
    """

    def __init__(self, capacity: int, lower, upper, cell_size: float):
        if not cell_size > 0:
            raise ValueError(f"cell_size must be > 0, got {cell_size!r}")
        self.capacity = int(capacity)
        self.cell_size = float(cell_size)
        self.inv_cell = 1.0 / self.cell_size
        self.x0 = float(lower[0])
        self.y0 = float(lower[1])
        self.nx = int(math.floor((upper[0] - lower[0]) * self.inv_cell)) + 1
        self.ny = int(math.floor((upper[1] - lower[1]) * self.inv_cell)) + 1
        padded_cells = (self.nx + 2 * PAD) * (self.ny + 2 * PAD)
        wanted = min(2 * self.capacity, padded_cells)
        self.table_size = _next_pow2(max(MIN_TABLE_SIZE, wanted))
        self.mask = self.table_size - 1
        self.dense = padded_cells <= self.table_size
        self.chunk = _next_pow2(math.isqrt(self.table_size))
        self.n_chunks = self.table_size // self.chunk
        self.count = ti.field(ti.i32)
        self.start = ti.field(ti.i32)
        self.chunk_sum = ti.field(ti.i32)
        self.bucket = ti.field(ti.i32)
        self.rank = ti.field(ti.i32)
        self.order = ti.field(ti.i32)
        builder = ti.FieldsBuilder()
        builder.dense(ti.i, self.table_size).place(self.count)
        builder.dense(ti.i, self.table_size + 1).place(self.start)
        builder.dense(ti.i, self.n_chunks).place(self.chunk_sum)
        builder.dense(ti.i, self.capacity).place(self.bucket, self.rank, self.order)
        self._tree = builder.finalize()

    def destroy(self) -> None:
        """Free the hash's memory."""
        self._tree.destroy()

    def bytes_per_particle(self) -> float:
        """Hash memory in bytes per particle of capacity."""
        total = 4 * (2 * self.table_size + 1 + self.n_chunks + 3 * self.capacity)
        return total / max(1, self.capacity)

    @ti.func
    def cell_of(self, x):
        """Integer cell coordinates of position ``x``."""
        origin = ti.Vector([self.x0, self.y0])
        return ti.floor((x - origin) * self.inv_cell, ti.i32)

    @ti.func
    def bucket_of(self, c):
        """Bucket of the cell with integer coordinates ``c`` (any cell, even outside)."""
        return ((c[0] + PAD) + (c[1] + PAD) * (self.nx + 2 * PAD)) & self.mask

    def rebuild(self, state: ParticleState, n: int) -> None:
        """Sort the ``n`` live particles of ``state`` by bucket and reorder their data."""
        if n > 0:
            _rebuild(self, state, n)


@ti.func
def rebuild_hash(grid: ti.template(), state: ti.template(), n):
    """The rebuild as a sequence of parallel loops, for kernels to include (one launch):
    count per bucket, exclusive prefix sum, scatter, sort each bucket by id and gather its
    particles into the buffers, adopt the buffers."""
    _count_particles(grid, state, n)
    _exclusive_scan(grid)
    _scatter(grid, n)
    _sort_and_gather(grid, state)
    adopt_buffers(state, n)


@ti.kernel
def _rebuild(grid: ti.template(), state: ti.template(), n: ti.i32):
    rebuild_hash(grid, state, n)


@ti.func
def _count_particles(grid: ti.template(), state: ti.template(), n):
    for i in range(n):
        b = grid.bucket_of(grid.cell_of(state.x[i]))
        grid.bucket[i] = b
        grid.rank[i] = ti.atomic_add(grid.count[b], 1)


@ti.func
def _exclusive_scan(grid: ti.template()):
    """``start[b] = sum(count[:b])`` in two parallel loops: a scan within each chunk of
    buckets, then each chunk sums the totals of the chunks before it (about the square root of
    the table's size of them, so all chunks together read about half the table's size of
    sums, no more than the first loop) and adds that offset to its buckets, clearing their
    counts for the next rebuild. (A serial scan of the chunk sums would be one more loop, run
    by one thread: a few microseconds here, but a long chain of dependent memory reads on a
    GPU.)"""
    for c in range(grid.n_chunks):
        running = 0
        for k in range(c * grid.chunk, (c + 1) * grid.chunk):
            grid.start[k] = running
            running += grid.count[k]
        grid.chunk_sum[c] = running
    for c in range(grid.n_chunks):
        offset = 0
        for earlier in range(c):
            offset += grid.chunk_sum[earlier]
        for k in range(c * grid.chunk, (c + 1) * grid.chunk):
            grid.start[k] += offset
            grid.count[k] = 0
        if c == grid.n_chunks - 1:
            grid.start[grid.table_size] = offset + grid.chunk_sum[c]  # = n


@ti.func
def _scatter(grid: ti.template(), n):
    for i in range(n):
        grid.order[grid.start[grid.bucket[i]] + grid.rank[i]] = i


@ti.func
def _sort_and_gather(grid: ti.template(), state: ti.template()):
    """Insertion-sort each bucket's slots by stable id (buckets hold a handful of particles),
    then copy its particles into their new slots of the buffers."""
    for b in range(grid.table_size):
        first = grid.start[b]
        end = grid.start[b + 1]
        for k in range(first + 1, end):
            moving = grid.order[k]
            key = state.pid[moving]
            m = k
            while m > first and state.pid[grid.order[m - 1]] > key:
                grid.order[m] = grid.order[m - 1]
                m -= 1
            grid.order[m] = moving
        for k in range(first, end):
            gather_slot(state, k, grid.order[k])


@ti.func
def _visit_run(
    state: ti.template(),
    model: ti.template(),
    i,
    xi,
    h2,
    begin,
    end,
    flip,
    offset,
    ghost: ti.template(),
    task: ti.template(),
    acc: ti.template(),
):
    for j in range(begin, end):
        xj = state.x[j]
        if ti.static(ghost):
            xj = flip * xj + offset  # the mirror image of particle j
        x_ij = xi - xj
        r2 = x_ij.dot(x_ij)
        if r2 < h2:
            task(state, model, i, j, x_ij, r2, flip, acc)


@ti.func
def _visit_around(
    grid: ti.template(),
    state: ti.template(),
    model: ti.template(),
    i,
    xi,
    query,
    h2,
    flip,
    offset,
    ghost: ti.template(),
    task: ti.template(),
    acc: ti.template(),
):
    """Visit the particles ``j`` stored in the 3 x 3 cells round ``query``."""
    c = grid.cell_of(query)
    if ti.static(grid.dense):
        for dy in ti.static(range(-1, 2)):
            first = grid.bucket_of(c + ti.Vector([-1, dy]))
            last = first + 2
            end = grid.start[last + 1]
            _visit_run(
                state, model, i, xi, h2, grid.start[first], end, flip, offset, ghost, task, acc
            )
    else:
        seen = ti.Vector([-1] * 9, ti.i32)
        for s in ti.static(range(9)):
            b = grid.bucket_of(c + ti.Vector([s % 3 - 1, s // 3 - 1]))
            fresh = True
            for e in ti.static(range(s)):
                if seen[e] == b:
                    fresh = False
            seen[s] = b
            if fresh:
                first = grid.start[b]
                _visit_run(
                    state,
                    model,
                    i,
                    xi,
                    h2,
                    first,
                    grid.start[b + 1],
                    flip,
                    offset,
                    ghost,
                    task,
                    acc,
                )


@ti.func
def for_each_ghost(
    grid: ti.template(),
    state: ti.template(),
    model: ti.template(),
    i,
    task: ti.template(),
    acc: ti.template(),
):
    """Visit the mirror images of particles across the box walls that lie within ``h`` of
    ``x_i``: across the one or two walls nearer than ``h``, and across both at a corner.

    The image of ``x_j`` across the walls ``F`` is ``flip * x_j + offset`` with ``flip = -1``
    on mirrored axes (``+1`` elsewhere) and ``offset = 2 b`` there; ``task`` gets ``flip`` to
    mirror ``v_j`` the same way (free slip: the normal component reversed).
    """
    xi = state.x[i]
    h = model.h[None]
    lo = model.lower[None]
    hi = model.upper[None]
    wall = ti.Vector.zero(float, DIM)
    near = ti.Vector.zero(ti.i32, DIM)
    for a in ti.static(range(DIM)):
        if xi[a] - lo[a] < h:
            near[a] = 1
            wall[a] = lo[a]
        elif hi[a] - xi[a] < h:
            near[a] = 1
            wall[a] = hi[a]
    for image in ti.static(range(1, 2**DIM)):
        use = True
        flip = ti.Vector.one(float, DIM)
        offset = ti.Vector.zero(float, DIM)
        for a in ti.static(range(DIM)):
            if ti.static(image >> a & 1):
                if near[a] == 0:
                    use = False
                flip[a] = -1.0
                offset[a] = 2.0 * wall[a]
        if use:
            query = flip * xi + offset
            _visit_around(grid, state, model, i, xi, query, h * h, flip, offset, True, task, acc)


@ti.func
def for_each_neighbour(
    grid: ti.template(),
    state: ti.template(),
    model: ti.template(),
    i,
    task: ti.template(),
    acc: ti.template(),
):
    """Call ``task(state, model, i, j, x_ij, r2, flip, acc)`` for every particle ``j``
    (``i`` itself included) with ``r2 = |x_ij|^2 < h^2``, ``h = model.h``, and, when the model
    mirrors the walls, for every ghost image of a particle (``x_ij`` then points from the
    image, and ``flip`` mirrors ``v_j``; it is all ones for real neighbours). The hash must
    have been rebuilt on ``state.x``.

    The one neighbour visitor: every per-pair physics term is a ``@ti.func`` handed to it, and
    ``acc`` (a local scalar or vector, passed by reference) accumulates its result.
    """
    xi = state.x[i]
    h = model.h[None]
    ones = ti.Vector.one(float, DIM)
    zeros = ti.Vector.zero(float, DIM)
    _visit_around(grid, state, model, i, xi, xi, h * h, ones, zeros, False, task, acc)
    if ti.static(model.mirror_walls):
        for_each_ghost(grid, state, model, i, task, acc)


__all__ = ["SpatialHash", "for_each_ghost", "for_each_neighbour", "rebuild_hash"]
