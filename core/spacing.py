"""The local spacing of a scatter of nodes: what an element size is at each node.

The adaptive boundary judges every Delaunay triangle against it, and the quality mesh sizes its
elements and chooses how to take its depths by it. A node's spacing is its element size (the
longest edge of its smallest well-shaped triangle), or the distance to its fourth nearest node
where that is larger (in an irregular scatter the smallest triangle round a node is much smaller
than the spacing). On a survey track (its nearest nodes lie in a line) whose next track is much
further away than the soundings along it, it is the distance to that track. Caps keep a node at
the head of a narrow inlet, or at the end of a lone track, from taking an element across the
land. The numbers are :class:`SpacingThresholds`; how each was chosen is in docs/tuning-log.md.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np
from scipy.spatial import cKDTree

from .rows import row_kth, row_max
from .topology import CHUNK, Corners, over_blocks, spatial_order
from .triangulate import centre_of


@dataclass(frozen=True)
class SpacingThresholds:
    """The numbers of the spacing rule: ratios unless a field says otherwise, lengths in node
    spacings, so the rule holds at any survey density. Each was chosen on the fidelity and
    robustness benchmarks; docs/tuning-log.md ("Spacing") has the measurements."""

    well_shaped_radius: float = 0.75
    """Circumradius / longest edge under which a triangle is well shaped (its largest angle
    under about 138 degrees): the triangles whose longest edge can be an element size."""
    density_neighbour: int = 4
    """(count) The nearest node whose distance is the spacing's floor: in an irregular scatter
    the smallest triangle round a node is much smaller than the spacing."""
    track_neighbours: int = 8
    """(count) Nearest nodes whose main axis is a node's own survey line."""
    track_flatness: float = 0.1
    """Minor / major variance of those nodes below which they lie on a line (a track)."""
    track_off_line_sine: float = 0.8
    """Sine (53 degrees) of an edge off the line above which it reaches the next track."""
    track_near_duplicate: float = 0.25
    """Of the along-track spacing: shorter edges are GPS noise, in any direction."""
    track_min_anisotropy: float = 3.0
    """Next track / sounding spacing above which the track spacing sets the scale."""
    track_max_anisotropy: float = 30.0
    """Sounding spacings beyond which tracks are separate tracks, not one survey of the water
    between them. Cross-sections further apart lose water between them; lifting it to 100
    webbed the synthetic survey lines (0.0232) and put slivers over land on the Coos Bay grid."""
    cap: float = 2.5
    """A spacing is at most this times the median spacing of its nearest nodes (and, at a lone
    track's end, times the largest of theirs). Before it, a river one spacing wide webbed 0.0060
    of its area (0.0002 after); the lone-track cap took the Coos Bay survey's mesh over land
    from 1.14 to 0.0005 km2."""
    across_sine: float = 0.5
    """Sine (30 degrees) of an edge off a node's own line above which it reaches the other bank
    (``across``, which the levee rule reads)."""


SPACING = SpacingThresholds()
NEAREST_COUNT = SPACING.track_neighbours + 1  # the nearest nodes a spacing needs, the node itself first


@dataclass(frozen=True)
class TriangleShapes:
    """Per triangle of a triangulation: ``longest (m,)`` edge, circumradius ``radius (m,)``
    (inf for a flat one), ``height (m,)`` over the longest edge and ``edges (m, 3)``, the length
    of the edge opposite each corner."""

    longest: np.ndarray
    radius: np.ndarray
    height: np.ndarray
    edges: np.ndarray

    @property
    def area(self) -> np.ndarray:
        """``(m,)``: half the height times the longest edge."""
        return 0.5 * self.height * self.longest


def triangle_shapes(xy: np.ndarray, triangles: np.ndarray) -> TriangleShapes:
    """The :class:`TriangleShapes` of ``triangles (m, 3)`` over ``xy (n, 2)``."""
    x, y = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])  # gathers from strided columns are slower
    m = triangles.shape[0]
    longest, radius, height, edges = np.empty(m), np.empty(m), np.empty(m), np.empty((m, 3))

    def block(start: int, stop: int) -> None:  # by blocks: 0.62 s against 0.21 s for 2M triangles
        part = slice(start, stop)
        a, b, c = triangles[part, 0], triangles[part, 1], triangles[part, 2]
        ax, ay, bx, by, cx, cy = x[a], y[a], x[b], y[b], x[c], y[c]
        la = np.hypot(cx - bx, cy - by)  # the edge opposite each corner
        lb = np.hypot(ax - cx, ay - cy)
        lc = np.hypot(bx - ax, by - ay)
        area = 0.5 * np.abs((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))
        longest[part] = np.maximum(np.maximum(la, lb), lc)
        with np.errstate(divide="ignore", invalid="ignore"):
            radius[part] = np.nan_to_num(la * lb * lc / (4.0 * area), nan=np.inf, posinf=np.inf)
            height[part] = np.nan_to_num(2.0 * area / longest[part])
        edges[part, 0], edges[part, 1], edges[part, 2] = la, lb, lc

    over_blocks(block, m)
    return TriangleShapes(longest=longest, radius=radius, height=height, edges=edges)


@dataclass(frozen=True)
class NodeSpacing:
    """Per node, each ``(n,)``: ``element`` size; ``across``, the distance to its nearest node off
    its own line (the other bank of a levee); ``spacing``, what its triangles are judged by;
    ``around``, the median spacing of its nearest nodes; ``along``, the distance to its second
    nearest node (the sounding spacing along a track, one near-duplicate ignored)."""

    element: np.ndarray
    across: np.ndarray
    spacing: np.ndarray
    around: np.ndarray
    along: np.ndarray


def nearest_nodes(xy: np.ndarray, k: int = NEAREST_COUNT, workers: int = -1,
                  all_cores_once: Optional[threading.Event] = None) -> Tuple[np.ndarray, np.ndarray]:
    """``(distance (n, k), index (n, k))``: the ``k`` nearest nodes of each node of ``xy (n, 2)``,
    itself first. Ties among equal distances follow the order of ``xy``: give it the nodes in
    the canonical spatial order for a result that does not depend on the order of input rows.
    Needs only the positions, so the pipeline runs it beside the triangulation, on ``workers``
    threads until ``all_cores_once`` is set (the triangulation is done), then on every core."""
    k = min(k, xy.shape[0])
    tree = cKDTree(xy, balanced_tree=False, compact_nodes=False)  # built 0.07 s against 0.29 s at 1M
    if all_cores_once is None:
        return tree.query(xy, k=k, workers=workers)
    distance, index = np.empty((xy.shape[0], k)), np.empty((xy.shape[0], k), dtype=np.intp)
    for start in range(0, xy.shape[0], CHUNK):  # each node's answer is its own: any blocks
        part = slice(start, start + CHUNK)
        found = tree.query(xy[part], k=k, workers=-1 if all_cores_once.is_set() else workers)
        distance[part], index[part] = found[0].reshape(-1, k), found[1].reshape(-1, k)
    return (distance, index) if k > 1 else (distance[:, 0], index[:, 0])


def data_spacing(xy: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """``(n,)``: the spacing of the nodes ``xy (n, 2)`` on their triangulation ``triangles``
    (any order of the nodes; coordinates are centred here)."""
    local = xy - centre_of(xy)
    return node_spacing(local, triangles, triangle_shapes(local, triangles)).spacing


def node_spacing(xy: np.ndarray, triangles: np.ndarray, shapes: TriangleShapes,
                 corners: Optional[Corners] = None, nearest: Optional[Tuple[np.ndarray, np.ndarray]] = None,
                 thresholds: SpacingThresholds = SPACING) -> NodeSpacing:
    """The :class:`NodeSpacing` of the nodes ``xy (n, 2)`` (centred coordinates) on their
    triangulation ``triangles (m, 3)`` with its ``shapes``. ``nearest``: the :func:`nearest_nodes`
    of ``xy`` when ``xy`` is in the canonical spatial order (else they are found here, on that
    order)."""
    n = xy.shape[0]
    t = thresholds
    corners = corners if corners is not None else Corners(triangles, n)
    longest, radius = shapes.longest, shapes.radius
    well = np.where(radius <= t.well_shaped_radius * longest, longest, np.inf)
    element = corners.per_node(well, np.minimum, np.inf)
    if not np.isfinite(element[corners.present]).all():
        element = np.where(np.isfinite(element), element, corners.per_node(longest, np.minimum, np.inf))

    # Each node's own line: the main axis of its nearest nodes.
    if nearest is None:
        order = spatial_order(xy)
        sorted_xy = xy[order]
        distance, near = nearest_nodes(sorted_xy, t.track_neighbours + 1)
    else:
        order, sorted_xy = np.arange(n), xy
        distance, near = nearest
    angle, flatness = np.empty(n), np.empty(n)
    angle[order], flatness[order] = _line_axes(sorted_xy, near)
    cos_axis, sin_axis = np.cos(angle), np.sin(angle)
    along = np.empty(n)
    along[order] = distance[:, min(2, distance.shape[1] - 1)]  # the second nearest: one near-duplicate is ignored
    across, next_track, next_node = _off_line_edges(xy, corners, cos_axis, sin_axis, along, t)
    across = np.where(np.isfinite(across), across, element)
    exposed = np.isfinite(next_track)
    next_track = np.where(exposed, next_track, element)
    # Only on a survey track, where the next track is much further than the soundings are
    # apart, does the next track set the spacing; tracks further apart than track_max_anisotropy
    # times their sounding spacing are separate tracks, not a survey of the water between them.
    # Land has no nodes, so a shore node's nearest nodes are all in the water.
    density = np.empty(n)
    density[order] = np.maximum(element[order], distance[:, min(t.density_neighbour, distance.shape[1] - 1)])
    on_track = (flatness < t.track_flatness) & (next_track > t.track_min_anisotropy * density)
    spacing = np.where(on_track, np.minimum(next_track, t.track_max_anisotropy * along), density)
    _lend_track_spacing(spacing, flatness, exposed, on_track, next_node, along, order, near, t)
    # A node at the head of a narrow inlet or cove has no small well-shaped triangle: its element
    # is one spanning the land. Its nearest nodes (along the shore, on both sides) know better:
    # a spacing is never more than ``cap`` times theirs. At the end of a lone track most of them
    # can be such nodes; once capped, the largest of theirs is a guard there too, for a spacing
    # out of all proportion to the nodes round it (a track's next one, however noisy the
    # soundings along it, is under track_max_anisotropy times their reach).
    around = np.empty(n)
    around[order] = _median_of_others(spacing, order, near)
    spacing = np.minimum(spacing, t.cap * around)
    if near.shape[1] > 1:  # only a node over ``cap`` times its nearest one's can be over their largest
        rows = np.flatnonzero((spacing[order] > t.cap * spacing[order[near[:, 1]]])
                              & (spacing[order] > t.track_max_anisotropy * distance[:, -1]))
        others = order[near[rows, 1:]]
        spacing[order[rows]] = np.minimum(spacing[order[rows]], t.cap * row_max(spacing[others]))
    around[order] = _median_of_others(spacing, order, near)
    return NodeSpacing(element=element, across=across, spacing=spacing, around=around, along=along)


def _line_axes(xy: np.ndarray, near: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """``(angle, flatness)``, each ``(n,)``: the direction of the main axis of each node's
    ``near (n, k)`` nearest nodes (itself included: its zero offset adds nothing) and how flat
    they lie (minor over major variance; 0 on a straight track)."""
    n, k = near.shape
    x, y = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])
    angle, flatness = np.empty(n), np.empty(n)

    def block(lo: int, hi: int) -> None:
        dx = x[near[lo:hi]] - x[lo:hi, None]
        dy = y[near[lo:hi]] - y[lo:hi, None]
        cxx = (dx * dx).sum(axis=1) / (k - 1)
        cyy = (dy * dy).sum(axis=1) / (k - 1)
        cxy = (dx * dy).sum(axis=1) / (k - 1)
        angle[lo:hi] = 0.5 * np.arctan2(2.0 * cxy, cxx - cyy)
        trace, det = cxx + cyy, cxx * cyy - cxy ** 2
        root = np.sqrt(np.maximum(trace ** 2 / 4 - det, 0))
        flatness[lo:hi] = (trace / 2 - root) / np.maximum(trace / 2 + root, 1e-300)

    over_blocks(block, n)
    return angle, flatness


def _off_line_edges(xy: np.ndarray, corners: Corners, cos_axis: np.ndarray, sin_axis: np.ndarray,
                    along: np.ndarray, t: SpacingThresholds) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(across, next_track, next_node)``, each ``(n,)``: per node, its shortest edge more than
    ``across_sine`` (and ``track_off_line_sine``) off its own line, ignoring edges shorter than
    ``track_near_duplicate`` of ``along`` (GPS noise along a track lies in any direction); inf
    where none; and the node at the far end of the second (-1 where none). Squared lengths and
    squared sines (cross product over length) spare a root per edge; the edges are taken in
    blocks of nodes."""
    x, y = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])
    across, next_track = np.full(corners.n, np.inf), np.full(corners.n, np.inf)
    next_node = np.full(corners.n, -1, dtype=np.int64)
    present, first = corners.present, corners.first
    ends = np.append(first[1:], corners.node.size)
    edge_end = corners.edge_end

    def block(lo: int, hi: int) -> None:
        c0, c1 = int(first[lo]), int(ends[hi - 1])
        start, end = corners.node[c0:c1], edge_end[c0:c1]
        vx = x[end] - x[start]
        vy = y[end] - y[start]
        length2 = vx * vx + vy * vy
        cross = vx * sin_axis[start] - vy * cos_axis[start]
        cross *= cross
        real = length2 >= (t.track_near_duplicate * along[start]) ** 2
        off_row = real & (cross > t.across_sine ** 2 * length2)
        offsets = first[lo:hi] - c0
        nodes = present[lo:hi]
        across[nodes] = np.minimum.reduceat(np.where(off_row, length2, np.inf), offsets)
        off_row &= cross > t.track_off_line_sine ** 2 * length2  # now off the line (a steeper angle)
        shortest = np.minimum.reduceat(np.where(off_row, length2, np.inf), offsets)
        next_track[nodes] = shortest
        at_shortest = off_row & (length2 == np.repeat(shortest, ends[lo:hi] - first[lo:hi]))
        next_node[nodes] = np.maximum.reduceat(np.where(at_shortest, end, -1), offsets)

    over_blocks(block, present.size)
    return np.sqrt(across), np.sqrt(next_track), next_node


def _lend_track_spacing(spacing: np.ndarray, flatness: np.ndarray, exposed: np.ndarray, on_track: np.ndarray,
                        next_node: np.ndarray, along: np.ndarray, order: np.ndarray, near: np.ndarray,
                        t: SpacingThresholds) -> None:
    """In place on ``spacing (n,)``: a sounding hidden in its track's noise (on a line, with no
    Delaunay edge off it) takes the median spacing of the track soundings among its nearest
    whose edge to the next track ends on a line too (a track faces a track; a creek's bank
    faces the land's far shore), at most track_max_anisotropy times its sounding spacing."""
    on_line = flatness < t.track_flatness
    lender = on_track & exposed & (next_node >= 0) & on_line[np.maximum(next_node, 0)]
    rows = np.flatnonzero((on_line & ~exposed)[order])
    if rows.size == 0 or near.shape[1] < 2 or not lender.any():
        return
    others = order[near[rows, 1:]]
    lent = np.where(lender[others], spacing[others], np.nan)
    has = np.isfinite(lent).any(axis=1)
    rows, lent = rows[has], lent[has]
    count = np.isfinite(lent).sum(axis=1)
    lent = np.sort(np.where(np.isfinite(lent), lent, np.inf), axis=1)
    median = lent[np.arange(lent.shape[0]), count // 2]  # the upper median of the finite ones
    nodes = order[rows]
    spacing[nodes] = np.maximum(spacing[nodes], np.minimum(median, t.track_max_anisotropy * along[nodes]))


def _median_of_others(values: np.ndarray, order: np.ndarray, near: np.ndarray) -> np.ndarray:
    """``(n,)`` in the order of ``near (n, k)`` (rows: nodes ``order``, columns: their nearest
    nodes, themselves first, as positions in ``order``): the median of ``values`` over each
    node's other nearest nodes (the upper one of an even count), in blocks of nodes."""
    k = near.shape[1] - 1
    if k < 1:
        return values[order].copy()
    out = np.empty(near.shape[0])

    def block(lo: int, hi: int) -> None:
        out[lo:hi] = row_kth(values[order[near[lo:hi, 1:]]], k // 2)

    over_blocks(block, near.shape[0])
    return out
