"""The neighbour visitor's chunked walks (:func:`~taichi_sph.core.neighbours.
for_each_candidate`), for tasks written without branches (PERFORMANCE.md): every candidate of
a run of cells, in chunks of a constant ``CHUNK`` lanes, the task masking those outside the
support. The compiler turns a chunk into vector code, where a loop of data-dependent length
with a test in it stays scalar. A run's chunks (:func:`visit_run_in_chunks`) add their
vectors' lanes up at each run's end; the rows together (:func:`visit_rows_together`), once
a particle.
"""

import taichi as ti

from .fields import DIM, READ_AHEAD

CHUNK = READ_AHEAD + 1
"""Lanes of a chunk: a constant trip count, which the compiler vectorises whole (16: two
vectors of 8 lanes; 8 it unrolls and leaves scalar). A chunk reads up to ``CHUNK - 1`` slots
past a run's last candidate, which the fields allocate
(:data:`~taichi_sph.core.fields.READ_AHEAD`)."""
BEYOND = 1e30
"""``r2`` (m^2) given to the candidates past a run's end in a chunk: beyond any support."""
TOGETHER = 2
"""The visitor's walk of :func:`visit_rows_together` (``chunked = TOGETHER`` in
:func:`~taichi_sph.core.neighbours.for_each_candidate`)."""


@ti.func
def visit_run_in_chunks(
    state: ti.template(),
    params: ti.template(),
    i,
    xi,
    begin,
    end,
    flip,
    task: ti.template(),
    acc: ti.template(),
):
    """The candidates ``begin .. end - 1`` in chunks, ``r2 = BEYOND`` past ``end``."""
    base = begin
    while base < end:
        for k in range(CHUNK):
            j = base + k
            x_ij = xi - state.x[j]
            r2 = ti.select(j < end, x_ij.dot(x_ij), BEYOND)
            task(state, params, i, j, x_ij, r2, flip, acc)
        base += CHUNK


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
    particle rather than once per row (for a task of few sums: many spill out of the vector
    registers, PERFORMANCE.md). A row shorter than the longest stops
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
