"""Which pairs of delta-SPH particles count, and how a particle's pairs are walked: the
chunked walk of :func:`~taichi_sph.core.neighbours.for_each_candidate` where the pair terms
vectorise (PERFORMANCE.md), in sight of each other past the obstacles
(:mod:`taichi_sph.core.sight`), inside the support."""

import taichi as ti

from ..fields import WALL
from ..hashing import BUCKETS
from ..neighbours import for_each_candidate
from ..sight import blocked, near_obstacle, sees_wall

DENSE_BUCKETS = 4
"""Buckets a particle of capacity that the spatial hash may take for the chunked walk: its
table (two ``i32`` a bucket) then costs up to 64 bytes a particle, against 32 by default."""


@ti.data_oriented
class DeltaPairWalk:
    """A base of :class:`~taichi_sph.core.schemes.delta_terms.DeltaPairTerms` (whose static
    ``several_liquids`` and ``obstacle_walls`` flags it reads)."""

    def chunked(self, params) -> bool:
        """Whether the pair terms take the chunked walk (:func:`~taichi_sph.core.neighbours.
        for_each_candidate`): on a CPU, for one liquid without solutes or obstacles, whose
        terms load every field straight (several liquids load through their groups, and
        the sight test loops over the obstacles' segments: both stay scalar), and where the
        spatial hash is dense (``params.dense_cells``), so that a row of five cells is one
        run (in shared buckets each cell is a run of about two candidates, of which a chunk
        would compute 16: the Lobovsky tank's 12,800 particles stepped 2.4 times slower so)."""
        cpu = ti.lang.impl.current_cfg().arch in (ti.x64, ti.arm64)
        return cpu and params.dense_cells and self.loads_straight(params.solutes)

    def loads_straight(self, solutes: bool) -> bool:
        """Whether the pair terms load every field straight: one liquid, without solutes
        (``solutes``) or obstacles."""
        return not (self.several_liquids or solutes or self.obstacle_walls)

    def hash_buckets(self, solutes: bool) -> int:
        """:data:`DENSE_BUCKETS` where the pair terms load straight (:meth:`loads_straight`),
        so that a tank of up to four times as many padded cells as particles (the Lobovsky
        tank at 80 across H: 2.2 times) has a dense hash and its pairs the chunked walk; else
        the default."""
        return DENSE_BUCKETS if self.loads_straight(solutes) else BUCKETS

    @ti.func
    def pairs(
        self,
        grid: ti.template(),
        state: ti.template(),
        params: ti.template(),
        i,
        task: ti.template(),
        acc: ti.template(),
    ):
        """``task``'s sum over particle ``i``'s pairs, in :meth:`chunked`'s walk."""
        chunked = ti.static(self.chunked(params))
        for_each_candidate(grid, self, state, params, i, task, acc, chunked)

    @ti.func
    def add_pair(
        self,
        state: ti.template(),
        params: ti.template(),
        i,
        j,
        x_ij,
        r2,
        pair: ti.template(),
        acc: ti.template(),
    ):
        """``acc += pair(state, params, i, j, x_ij, r2)`` where pair ``j`` counts for particle
        ``i``: in the chunked walk for every candidate, without a branch, the pair term
        adding nothing for ``j == i`` or outside the support itself (:meth:`inside`; no
        obstacle hides a pair there); else behind a branch (:meth:`sees`, the visitor having
        tested the support), which skips the pair's arithmetic."""
        if ti.static(self.chunked(params)):
            acc += pair(state, params, i, j, x_ij, r2)
        else:
            if j != i and self.sees(state, params, i, j):  # noqa: SIM102 (a compile-time else)
                acc += pair(state, params, i, j, x_ij, r2)

    @ti.func
    def inside(self, params: ti.template(), r2):
        """Whether a candidate at ``r2 = |x_ij|^2`` lies inside the support (in the scalar
        walk every pair does)."""
        support = self.support(params)
        return r2 < support * support

    @ti.func
    def other_group(self, params: ti.template(), gi, gj):
        """Whether groups ``gi`` and ``gj`` (of the liquids and, with solutes, the solids)
        differ: never for one liquid without solutes, whose particles and walls are all of
        group 0 (so that the chunked walk loads no groups)."""
        other = False
        if ti.static(self.several_liquids or params.solutes):
            other = gj != gi
        return other

    @ti.func
    def sees(self, state: ti.template(), params: ti.template(), i, j):
        """Whether particles ``i`` and ``j`` see each other past the obstacles (always in a
        tank without them): a wall particle of an obstacle only from its face's side."""
        seen = True
        if ti.static(self.obstacle_walls):
            table = params.obstacles
            face_i, face_j = state.face[i], state.face[j]
            if face_i.dot(face_i) + face_j.dot(face_j) > 0 or (state.near[i] and state.near[j]):
                if state.kind[i] == WALL:
                    seen = sees_wall(table, state.x[j], state.x[i], face_i)
                elif state.kind[j] == WALL:
                    seen = sees_wall(table, state.x[i], state.x[j], face_j)
                else:
                    seen = not blocked(table, state.x[i], state.x[j], True)
        return seen

    @ti.func
    def mark_near(self, state: ti.template(), params: ti.template(), n):
        """Which particles lie within a support of an obstacle (``state.near``), for
        :meth:`sees` (with obstacles only)."""
        if ti.static(self.obstacle_walls):
            for i in range(n):
                state.near[i] = near_obstacle(params.obstacles, state.x[i], self.support(params))
