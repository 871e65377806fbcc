"""The neighbour visitor's chunked walk (:func:`~taichi_sph.core.neighbours.
for_each_candidate`), for tasks written without branches (PERFORMANCE.md): every candidate
of the rows of cells round a particle, in chunks of a constant ``CHUNK`` lanes, the task
masking those outside the support. The compiler turns a chunk into vector code, where a
loop of data-dependent length with a test in it stays scalar; the rows are walked together,
so that it adds the vectors' lanes up once a particle, not once a row.
"""

import taichi as ti

from .fields import DIM, READ_AHEAD

CHUNK = READ_AHEAD + 1
"""Lanes of a chunk: a constant trip count, which the compiler vectorises whole (16: two
vectors of 8 lanes; 8 it unrolls and leaves scalar). A chunk reads up to ``CHUNK - 1`` slots
past a row's last candidate, which the fields allocate
(:data:`~taichi_sph.core.fields.READ_AHEAD`)."""
BEYOND = 1e30
"""``r2`` (m^2) given to the candidates past a row's end in a chunk: beyond any support."""


@ti.func
def visit_rows_together(
    grid: ti.template(),
    state: ti.template(),
    params: ti.template(),
    i,
    xi,
    c,
    task: ti.template(),
    acc: ti.template(),
):
    """The rows together: a dense hash's ``2 reach + 1`` rows of cells round cell ``c`` in
    one loop over ``CHUNK`` lanes, each lane visiting its candidate in every row, so that the
    compiler keeps the task's sums in vectors across the rows and adds their lanes up once per
    particle rather than once per row (PERFORMANCE.md). A row shorter than the longest stops
    advancing at its last chunk (its lanes masked), which keeps its reads within
    ``CHUNK - 1`` slots past its last candidate (an empty row's, past the slot before it)."""
    k = ti.static(grid.reach)
    rows = ti.static(2 * k + 1)
    begin = ti.Vector.zero(ti.i32, rows)
    length = ti.Vector.zero(ti.i32, rows)
    for r in ti.static(range(rows)):
        first = grid.bucket_of(c + ti.Vector([-k, r - k]))
        begin[r] = grid.start[first]
        length[r] = grid.start[first + 2 * k + 1] - begin[r]
    longest = length.max()
    flip = ti.Vector.one(float, DIM)
    done = 0
    while done < longest:
        last = ti.Vector.zero(ti.i32, rows)  # each row's chunk start, held at its last
        for r in ti.static(range(rows)):
            held = ti.max(length[r] - 1, 0) // CHUNK * CHUNK
            last[r] = ti.max(ti.min(begin[r] + ti.min(done, held), begin[r] + length[r] - 1), 0)
        for m in range(CHUNK):
            for r in ti.static(range(rows)):
                j = last[r] + m
                x_ij = xi - state.x[j]
                r2 = ti.select(done + m < length[r], x_ij.dot(x_ij), BEYOND)
                task(state, params, i, j, x_ij, r2, flip, acc)
        done += CHUNK
