"""The one neighbour visitor: every per-pair physics term is a ``@ti.func`` handed to it.

``task(state, params, i, j, x_ij, r2, flip, acc)`` is called for every particle ``j`` within
the scheme's support radius of particle ``i`` (``i`` itself included) and, when the scheme
mirrors the box walls, for every mirror image of a particle; ``acc`` (a local scalar or
vector, passed by reference) accumulates the task's result. The spatial hash
(:mod:`taichi_sph.core.hashing`) must have been sorted on ``state.x``.

:func:`for_each_candidate` is the same visitor for tasks written without branches
(PERFORMANCE.md), walking the rows of cells together in chunks of lanes
(:mod:`taichi_sph.core.chunks`).
"""

import taichi as ti

from .chunks import visit_rows_together
from .fields import DIM


@ti.func
def _visit_run(
    state: ti.template(),
    params: ti.template(),
    i,
    xi,
    r2_max,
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
        if r2 < r2_max:
            task(state, params, i, j, x_ij, r2, flip, acc)


@ti.func
def _visit_around(
    grid: ti.template(),
    state: ti.template(),
    params: ti.template(),
    i,
    xi,
    query,
    r2_max,
    flip,
    offset,
    ghost: ti.template(),
    chunked: ti.template(),
    task: ti.template(),
    acc: ti.template(),
):
    """Visit the particles ``j`` stored in the ``2 reach + 1`` square cells round ``query``.

    The rows (and, in shared buckets, the cells) are a loop rather than unrolled, so that the
    task's code appears once: a task inlined nine or twelve times made kernels slow to
    compile."""
    c = grid.cell_of(query)
    k = ti.static(grid.reach)
    if ti.static(chunked):  # every candidate, the task masking those outside the support
        ti.static_assert(grid.dense and not ghost, "the chunked walk: a dense hash, no images")
        visit_rows_together(grid, state, params, i, xi, c, task, acc)
    elif ti.static(grid.dense):
        for dy in range(-k, k + 1):
            first = grid.bucket_of(c + ti.Vector([-k, dy]))
            last = first + 2 * k
            end = grid.start[last + 1]
            begin = grid.start[first]
            _visit_run(state, params, i, xi, r2_max, begin, end, flip, offset, ghost, task, acc)
    else:
        width = ti.static(2 * k + 1)
        seen = ti.Vector([-1] * (width * width), ti.i32)
        for s in range(width * width):
            b = grid.bucket_of(c + ti.Vector([s % width - k, s // width - k]))
            fresh = True
            for e in range(s):
                if seen[e] == b:
                    fresh = False
            seen[s] = b
            if fresh:
                lo, hi = grid.start[b], grid.start[b + 1]
                _visit_run(state, params, i, xi, r2_max, lo, hi, flip, offset, ghost, task, acc)


@ti.func
def for_each_ghost(
    grid: ti.template(),
    scheme: ti.template(),
    state: ti.template(),
    params: ti.template(),
    i,
    task: ti.template(),
    acc: ti.template(),
):
    """Visit the mirror images of particles across the box walls that lie within the support
    radius ``R`` of ``x_i``: across the one or two walls nearer than ``R``, and across both at
    a corner.

    The image of ``x_j`` across the walls ``F`` is ``flip * x_j + offset`` with ``flip = -1``
    on mirrored axes (``+1`` elsewhere) and ``offset = 2 b`` there; ``task`` gets ``flip`` to
    mirror ``v_j`` the same way (free slip: the normal component reversed).

    The three images are unrolled at compile time (the mirrored axes are then constants), as
    the Mueller 2003 scheme was first built: as a run-time loop the compiler fuses the image
    arithmetic differently on some CPUs (seen on an AVX2 machine without AVX-512), and the f64
    densities next to mirror walls moved in their last bit. Unrolled, they keep their bits
    on every machine tried, for about 0.6 s more of cold compile time per scene.
    """
    xi = state.x[i]
    reach = scheme.support(params)
    lo = params.lower[None]
    hi = params.upper[None]
    wall = ti.Vector.zero(float, DIM)
    near = ti.Vector.zero(ti.i32, DIM)
    for a in ti.static(range(DIM)):
        if xi[a] - lo[a] < reach:
            near[a] = 1
            wall[a] = lo[a]
        elif hi[a] - xi[a] < reach:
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
            r2_max = reach * reach
            _visit_around(
                grid, state, params, i, xi, query, r2_max, flip, offset, True, False, task, acc
            )


@ti.func
def _visit_own(
    grid: ti.template(),
    scheme: ti.template(),
    state: ti.template(),
    params: ti.template(),
    i,
    chunked: ti.template(),
    task: ti.template(),
    acc: ti.template(),
):
    """The particles (not their mirror images) round particle ``i``."""
    xi = state.x[i]
    reach = scheme.support(params)
    ones = ti.Vector.one(float, DIM)
    zeros = ti.Vector.zero(float, DIM)
    r2_max = reach * reach
    _visit_around(grid, state, params, i, xi, xi, r2_max, ones, zeros, False, chunked, task, acc)


@ti.func
def for_each_neighbour(
    grid: ti.template(),
    scheme: ti.template(),
    state: ti.template(),
    params: ti.template(),
    i,
    task: ti.template(),
    acc: ti.template(),
):
    """Call ``task(state, params, i, j, x_ij, r2, flip, acc)`` for every particle ``j``
    (``i`` itself included) with ``r2 = |x_ij|^2 < R^2``, ``R = scheme.support(params)``, and,
    when ``scheme.mirror_walls``, for every ghost image of a particle (``x_ij`` then points
    from the image, and ``flip`` mirrors ``v_j``; it is all ones for real neighbours)."""
    _visit_own(grid, scheme, state, params, i, False, task, acc)
    if ti.static(scheme.mirror_walls):
        for_each_ghost(grid, scheme, state, params, i, task, acc)


@ti.func
def for_each_candidate(
    grid: ti.template(),
    scheme: ti.template(),
    state: ti.template(),
    params: ti.template(),
    i,
    task: ti.template(),
    acc: ti.template(),
    chunked: ti.template(),
):
    """:func:`for_each_neighbour` for a task that masks its own pairs, adding nothing for
    ``j == i`` or ``r2 >= R^2`` without a branch. With ``chunked`` (compile-time, on a dense
    hash) the task is called for every candidate in the rows of cells round ``x_i``, the
    rows together in chunks of ``CHUNK`` lanes (:mod:`taichi_sph.core.chunks`), and for no
    mirror images; without it, as by :func:`for_each_neighbour`. The chunks pay on a CPU,
    where they vectorise if the task loads its fields straight, not through an index
    (PERFORMANCE.md)."""
    if ti.static(chunked):
        ti.static_assert(not scheme.mirror_walls, "the chunked walk has no mirror images")
        _visit_own(grid, scheme, state, params, i, chunked, task, acc)
    else:
        for_each_neighbour(grid, scheme, state, params, i, task, acc)


@ti.func
def for_each_near_point(
    grid: ti.template(),
    scheme: ti.template(),
    state: ti.template(),
    params: ti.template(),
    point,
    owner,
    task: ti.template(),
    acc: ti.template(),
):
    """Call ``task(state, params, owner, j, x_ij, r2, flip, acc)`` for every particle ``j``
    within the support radius of ``point`` (``x_ij = point - x_j``; no mirror images): the
    visitor of a probe (``owner``: the caller's index of the point)."""
    reach = scheme.support(params)
    ones = ti.Vector.one(float, DIM)
    zeros = ti.Vector.zero(float, DIM)
    r2_max = reach * reach
    _visit_around(
        grid, state, params, owner, point, point, r2_max, ones, zeros, False, False, task, acc
    )


__all__ = ["for_each_candidate", "for_each_ghost", "for_each_near_point", "for_each_neighbour"]
