"""A quality mesh without Gmsh: triangular lattices at the sizes the size function asks, joined
and smoothed (the "lattice" engine, beside Gmsh's).

The sizes from the smallest to the largest are cut into levels a factor STEP apart; each level's
lattice (equilateral, its spacing the level's size, aligned to the origin so that pieces of it
agree) fills the water where the size asked lies between its spacing and the next level's, and
keeps out of the rings and lines and of the finer levels' points. Inside a level the elements
are equilateral and stay as they are ("settled"); only the band at the shore and at the seams
between levels goes through rounds of constrained Delaunay triangulation (PythonCDT), the rings
and lines (resampled at the size already) being its constrained edges.

One size (one level): the band is the shore's rows, set right by one ODT move between rounds.
Several: a level is often under one element wide where the size grows at the grading asked, so
the seams are everywhere. There the levels start closer together (RELAXED_CLEARANCE), behind a
front row of equilateral elements on the shore's segments (Gmsh's Frontal-Delaunay starts the same
way), and DistMesh's springs (Persson and Strang, 2004) spread the nodes to the density the size
asks between the triangulations, so that neighbouring elements follow the size, not its levels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np
import shapely
from scipy.spatial import cKDTree

from ..progress import Progress, as_progress
from ..rows import row_max, row_min
from ..topology import boundary_edges, signed_areas, unique_edges
from .sizing import SizeField

STEP = 1.15  # size ratio between neighbouring lattice levels (under the grading asked)
EDGE_CLEARANCE = 0.6  # of the local size: no lattice point nearer the rings or lines
SEAM_CLEARANCE = 0.7  # of the local size: no point nearer a finer level's point
RELAXED_CLEARANCE = 0.35  # both, where the springs then spread the nodes (more than one level)
FRONT_EDGE_CLEARANCE = 1.0  # of the local size: the lattice's clearance of the rings behind the front row
FRONT_CLEARANCE = 0.7  # of its segment: no front-row point nearer another shore
ROUNDS = 3  # triangulations; an ODT move between each two
RELAX_ITERATIONS = 120  # spring relaxation steps where the size varies (more than one level)
RETRIANGULATE_EVERY = 20  # steps between two triangulations (30 spoils the grading: stale neighbours)
SPRING_SCALE = 1.15  # DistMesh's "Fscale": the springs' rest length over the size, so that they push
RELAX_STEP = 0.3  # of the force, per step
SETTLED_ANGLE = 55.0  # degrees: an element whose smallest angle is at least this needs no move


def lattice_mesh(domain, size: SizeField, *, lines: Sequence[np.ndarray] = (),
                 progress: Optional[Progress] = None) -> Tuple[np.ndarray, np.ndarray]:
    """``(nodes (N, 2), triangles (M, 3))``: the lattice engine's mesh of ``domain`` (a shapely
    (Multi)Polygon whose rings are resampled at the element size: they become the boundary
    nodes, one element edge per segment), sized by ``size``; ``lines`` ``(k, 2+)`` polylines
    inside it (vertices at the element size) are chains of element edges. Counter-clockwise."""
    from ..engine import constrained_delaunay

    progress = as_progress(progress)
    fixed_xy, edges = _constraints(domain, lines)
    progress.report(0.05, f"lattice engine: {fixed_xy.shape[0]:,} ring and line nodes")
    levels, boundary, front = _lattice_points(domain, size, fixed_xy, edges, progress.step(0.05, 0.35))
    inner = np.concatenate([front] + [level.points for level in levels]) if levels else np.zeros((0, 2))
    settled = _settled_triangles(levels, boundary, float(size.values.min())) + fixed_xy.shape[0] + front.shape[0]
    progress.report(0.4, f"lattice engine: {inner.shape[0]:,} lattice nodes, {settled.shape[0]:,} elements of "
                         "them settled")
    centre = 0.5 * (fixed_xy.min(axis=0) + fixed_xy.max(axis=0))
    points = np.vstack([fixed_xy, inner]) - centre
    # Only the rest (the shore's and the seams' band) is triangulated, round after round: the
    # settled elements' outline is a constraint of it, and a settled node never moves.
    outline = boundary_edges(settled)
    on_settled = np.zeros(points.shape[0], dtype=bool)
    on_settled[settled.ravel()] = True
    on_settled[outline.ravel()] = False  # the outline's nodes are the band's too
    band = np.flatnonzero(~on_settled)  # the rings' and lines' nodes first, as in points
    local = np.full(points.shape[0], -1, dtype=np.int64)
    local[band] = np.arange(band.size)
    band_edges = np.vstack([edges, local[outline]])
    held = np.zeros(band.size, dtype=bool)
    held[:fixed_xy.shape[0]] = True
    held[local[outline.ravel()]] = True
    band_points = points[band]
    graded = len(levels) > 1
    if graded:  # the size at each node as it was made; the springs move nodes by a fraction of it
        band_sizes = np.concatenate([size.at(fixed_xy), size.at(front)] + [level.sizes for level in levels])[band]
    rounds = RELAX_ITERATIONS // RETRIANGULATE_EVERY + 1 if graded else ROUNDS
    for round_number in range(rounds):
        if graded and round_number == rounds - 1:
            # The springs moved the band's nodes near the settled elements, whose outline would
            # force slivers against it: the last triangulation is of every node, the rings and
            # lines its only constraints (a settled element still Delaunay stays as it was).
            points[band] = band_points
            triangles, _, vertices = constrained_delaunay(points, edges, inside_rings=True, what="the rings and lines")
            progress.report(1.0)
            return _in_use(vertices + centre, triangles)
        triangles, _, vertices = constrained_delaunay(band_points, band_edges, inside_rings=True,
                                                      what="the rings and lines")
        progress.report(0.4 + 0.6 * (round_number + 1) / rounds)
        if round_number == rounds - 1:
            break
        fixed = np.zeros(vertices.shape[0], dtype=bool)
        fixed[:band.size] = held
        fixed[band.size:] = True  # points the triangulation added on a constraint
        if graded:
            added_sizes = size.at(vertices[band.size:] + centre) if vertices.shape[0] > band.size else np.zeros(0)
            band_points = _relaxed(vertices, triangles, np.concatenate([band_sizes, added_sizes]), fixed)[:band.size]
        else:
            band_points = _smoothed_where_needed(vertices, triangles, size, centre, fixed)[:band.size]
    # The band's vertices: its given points (moved) and those the triangulation added.
    added = vertices[band.size:]
    points[band] = vertices[:band.size]
    global_of = np.concatenate([band, points.shape[0] + np.arange(added.shape[0])])
    return _in_use(np.vstack([points, added]) + centre, np.vstack([settled, global_of[triangles]]))


def _in_use(nodes: np.ndarray, triangles: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """``(nodes (N', 2), triangles (M, 3))``: only the ``nodes`` some triangle uses, the
    triangles renumbered to them."""
    used = np.zeros(nodes.shape[0], dtype=bool)
    used[triangles.ravel()] = True
    renumber = np.cumsum(used) - 1
    return nodes[used], renumber[triangles]


def _relaxed(xy: np.ndarray, triangles: np.ndarray, node_sizes: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """``(n, 2)``: the nodes ``xy (n, 2)`` after RETRIANGULATE_EVERY steps of DistMesh's spring
    relaxation (Persson and Strang, 2004) on the edges of ``triangles (m, 3)``. Each edge pushes
    its ends apart where it is shorter than SPRING_SCALE times the size ``node_sizes (n,)`` at its
    middle, scaled so that the springs are in compression overall: the nodes spread out to the
    density the size asks, and the sizes of neighbouring elements follow it rather than the
    lattice levels. The ``fixed (n,)`` nodes stay; a move that would fold an element is taken
    back."""
    n = xy.shape[0]
    free = ~fixed
    a, b = unique_edges(triangles).T
    wanted = 0.5 * (node_sizes[a] + node_sizes[b])
    p = xy.copy()
    x, y = p[:, 0], p[:, 1]
    length = np.hypot(x[b] - x[a], y[b] - y[a])
    # The springs' scale over the whole band, once a round: the edges that move are few at the end.
    scale = SPRING_SCALE * math.sqrt(float((length * length).sum()) / float((wanted * wanted).sum()))
    near = free[a] | free[b]
    a, b, rest = a[near], b[near], wanted[near] * scale
    triangles = triangles[free[triangles].any(axis=1)]  # the elements a move can fold
    for _ in range(RETRIANGULATE_EVERY):
        dx, dy = x[b] - x[a], y[b] - y[a]
        length = np.hypot(dx, dy)
        push = np.maximum(rest - length, 0.0) / np.maximum(length, 1e-300) * RELAX_STEP
        fx, fy = dx * push, dy * push
        moved = p.copy()
        moved[:, 0] += np.where(free, np.bincount(b, weights=fx, minlength=n) - np.bincount(a, weights=fx, minlength=n), 0.0)
        moved[:, 1] += np.where(free, np.bincount(b, weights=fy, minlength=n) - np.bincount(a, weights=fy, minlength=n), 0.0)
        while True:
            folded = signed_areas(moved, triangles) <= 0.0
            if not folded.any():
                break
            back = np.unique(triangles[folded])
            moved[back] = p[back]
        p = moved
        x, y = p[:, 0], p[:, 1]
    return p


def _smoothed_where_needed(xy: np.ndarray, triangles: np.ndarray, size: SizeField, centre: np.ndarray,
                           fixed: np.ndarray) -> np.ndarray:
    """``xy`` after one ODT move of the nodes of the elements that are not equilateral yet (the
    seams and the shore) and of their neighbours; a lattice's inside is left as it is."""
    from ..mesh import min_angles
    from .smoothing import odt_smoothed

    rough = min_angles(xy, triangles) < SETTLED_ANGLE
    active = np.zeros(xy.shape[0], dtype=bool)
    active[triangles[rough].ravel()] = True
    near = active[triangles].any(axis=1)  # the elements round them
    local = np.flatnonzero(near)
    nodes = np.unique(triangles[local])
    index = np.full(xy.shape[0], -1, dtype=np.int64)
    index[nodes] = np.arange(nodes.size)
    moved = xy.copy()
    if nodes.size:
        held = fixed[nodes] | ~active[nodes]
        moved[nodes] = odt_smoothed(xy[nodes], index[triangles[local]], size.at(xy[nodes] + centre), held, rounds=1)
    return moved


def ring_segments(domain) -> Tuple[np.ndarray, np.ndarray]:
    """``(points (p, 2), edges (p, 2))``: the vertices of every ring of ``domain`` and its
    segments as index pairs."""
    pieces, segments, offset = [], [], 0
    for part in shapely.get_parts(domain):
        for ring in (part.exterior, *part.interiors):
            coords = np.asarray(ring.coords)[:-1, :2]
            k = coords.shape[0]
            pieces.append(coords)
            segments.append(offset + np.column_stack([np.arange(k), (np.arange(k) + 1) % k]))
            offset += k
    return np.concatenate(pieces), np.concatenate(segments)


def _constraints(domain, lines: Sequence[np.ndarray]) -> Tuple[np.ndarray, np.ndarray]:
    """``(points (p, 2), edges (e, 2))``: the rings' and lines' vertices (each once) and their
    segments as index pairs."""
    ring_points, ring_edges = ring_segments(domain)
    pieces, segments, offset = [ring_points], [ring_edges], ring_points.shape[0]
    for line in lines:
        coords = np.asarray(line)[:, :2]
        k = coords.shape[0]
        pieces.append(coords)
        segments.append(offset + np.column_stack([np.arange(k - 1), np.arange(1, k)]))
        offset += k
    points = np.concatenate(pieces)
    edges = np.concatenate(segments)
    unique, first, inverse = np.unique(points, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)  # each point once, in the order first given (a line ends on a ring vertex)
    rank = np.empty(order.size, dtype=np.int64)
    rank[order] = np.arange(order.size)
    edges = rank[inverse.ravel()][edges]
    edges = edges[edges[:, 0] != edges[:, 1]]
    return unique[order], edges


@dataclass(frozen=True)
class Level:
    """One level's lattice nodes ``points (q, 2)`` at their lattice ``rows`` and ``cols (q,)``
    (``x = (col + row % 2 / 2) * spacing``, ``y = row * spacing * sqrt(3) / 2``), and the size
    asked at each, ``sizes (q,)`` (the springs' rest lengths)."""

    spacing: float
    points: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    sizes: np.ndarray


def _lattice_points(domain, size: SizeField, fixed_xy: np.ndarray, edges: np.ndarray,
                    progress: Progress) -> Tuple[List[Level], cKDTree, np.ndarray]:
    """``(levels, boundary tree, front (f, 2))``: the lattice nodes inside ``domain``, level by
    level from the finest; the KD-tree of the points along the rings and lines (a quarter of the
    smallest size apart) and of the front row, which they keep clear of; and the front row
    (:func:`_front_row`; none for one level)."""
    low, high = float(size.values.min()), float(size.values.max())
    count = max(int(math.ceil(math.log(high / low) / math.log(STEP) - 1e-9)) + 1, 1) if high > low else 1
    # Anchored at the largest size: a constant size (most of a mesh of constant size mode) is a
    # level's spacing exactly.
    levels = high / STEP ** np.arange(count)[::-1]
    dense = shapely.get_coordinates(shapely.segmentize(shapely.linestrings(fixed_xy[edges]), 0.25 * low))
    boundary_tree = cKDTree(dense)
    # One level (one size) keeps its lattice as it is; several are spread by the springs after,
    # so they start closer together, behind a front row of equilateral elements on the shore.
    graded = count > 1
    edge_clearance = FRONT_EDGE_CLEARANCE if graded else EDGE_CLEARANCE
    seam_clearance = RELAXED_CLEARANCE if graded else SEAM_CLEARANCE
    shapely.prepare(domain)
    front = _front_row(domain, fixed_xy, edges, boundary_tree) if graded else np.zeros((0, 2))
    front_tree = cKDTree(front) if front.shape[0] else None
    kept: List[Level] = []
    kept_tree = None
    planes = Planes.of(size)
    for number, spacing in enumerate(levels):
        progress.report(number / len(levels))
        # A level's spacing is never more than the size asked there (up to STEP finer).
        lower = 0.0 if number == 0 else spacing
        upper = math.inf if number == len(levels) - 1 else spacing * STEP
        candidates, h, rows, cols = _level_candidates(planes, spacing, lower, upper)
        if candidates.shape[0] == 0:
            continue
        keep = shapely.contains_xy(domain, candidates[:, 0], candidates[:, 1])
        reach = float(h[keep].max()) if keep.any() else 0.0
        near = boundary_tree.query(candidates[keep], k=1, distance_upper_bound=edge_clearance * reach, workers=-1)[0]
        keep[keep] = near > edge_clearance * h[keep]
        if front_tree is not None and keep.any():
            near = front_tree.query(candidates[keep], k=1, distance_upper_bound=seam_clearance * reach, workers=-1)[0]
            keep[keep] = near > seam_clearance * h[keep]
        if kept_tree is not None and keep.any():
            # Sizes grow from level to level, so only the finer level just made meets this one.
            near = kept_tree.query(candidates[keep], k=1, distance_upper_bound=seam_clearance * reach, workers=-1)[0]
            keep[keep] = near > seam_clearance * h[keep]
        if keep.any():
            kept.append(Level(float(spacing), candidates[keep], rows[keep], cols[keep], h[keep]))
            kept_tree = cKDTree(candidates[keep])
    if front.shape[0]:
        boundary_tree = cKDTree(np.vstack([dense, front]))
    return kept, boundary_tree, front


def _front_row(domain, fixed_xy: np.ndarray, edges: np.ndarray, rings: cKDTree) -> np.ndarray:
    """``(f, 2)``: the apex of the equilateral element on each ring or line segment, on its
    water side, where it is clear of the other shores (FRONT_CLEARANCE); two apexes nearer each
    other than half a segment (at a sharp corner of the water) become one, half-way."""
    a, b = fixed_xy[edges[:, 0]], fixed_xy[edges[:, 1]]
    along = b - a
    length = np.hypot(along[:, 0], along[:, 1])
    normal = np.column_stack([-along[:, 1], along[:, 0]]) * (math.sqrt(3.0) / 2.0)
    middle = 0.5 * (a + b)
    apex = np.vstack([middle + normal, middle - normal])
    scale = np.concatenate([length, length])
    inside = shapely.contains_xy(domain, apex[:, 0], apex[:, 1])
    near = rings.query(apex, k=1, workers=-1)[0]
    keep = inside & (near > FRONT_CLEARANCE * scale)
    apex, scale = apex[keep], scale[keep]
    if apex.shape[0] < 2:
        return apex
    distance, nearest = cKDTree(apex).query(apex, k=2, workers=-1)
    distance, nearest = distance[:, 1], nearest[:, 1]
    close = np.flatnonzero(distance < 0.5 * np.minimum(scale, scale[nearest]))
    pairs = np.unique(np.sort(np.column_stack([close, nearest[close]]), axis=1), axis=0)
    drop = np.zeros(apex.shape[0], dtype=bool)
    merged = apex.copy()
    for i, j in pairs.tolist():  # in index order: the same mesh every run
        if not drop[i] and not drop[j]:
            merged[i] = 0.5 * (apex[i] + apex[j])
            drop[j] = True
    return merged[~drop]


def _settled_triangles(levels: Sequence[Level], boundary: cKDTree, low: float) -> np.ndarray:
    """``(t, 3)``: the equilateral elements of each level's lattice (indices into the levels'
    points, concatenated) that every constrained Delaunay triangulation of all the points keeps:
    no other point, and no ring or line, within their circumcircle. Taken where no corner has
    any of those within the circumradius and a margin (the ``boundary`` tree's samples of the
    rings and lines are a quarter of ``low`` apart) of itself: the farthest a point of the
    circumcircle is from every corner."""
    if not levels:
        return np.zeros((0, 3), dtype=np.int64)
    # A node's own lattice neighbours are a spacing away, beyond the reach: with one level only
    # the rings and lines can come near.
    lattice = cKDTree(np.vstack([level.points for level in levels])) if len(levels) > 1 else None
    found, offset = [], 0
    for level in levels:
        reach = level.spacing / math.sqrt(3.0) + 0.25 * low  # under the spacing to the node's neighbours
        alone = np.isinf(boundary.query(level.points, k=1, distance_upper_bound=reach, workers=-1)[0])
        if lattice is not None:
            alone[alone] = np.isinf(lattice.query(level.points[alone], k=2, distance_upper_bound=reach,
                                                  workers=-1)[0][:, 1])
        candidates = _lattice_elements(level.rows, level.cols)
        found.append(candidates[alone[candidates].all(axis=1)] + offset)
        offset += level.rows.size
    return np.concatenate(found)


def _lattice_elements(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """``(t, 3)``: the counter-clockwise equilateral elements whose three corners are among the
    lattice nodes at ``rows`` and ``cols (q,)`` (indices into them). Each node starts an upward
    element (it, its right neighbour, the node above between them) and a downward one (the
    right neighbour and the two nodes above it)."""
    width = int(cols.max() - cols.min()) + 3
    key = (rows - rows.min()) * width + (cols - cols.min() + 1)
    order = np.argsort(key)
    sorted_key = key[order]

    def index_of(row: np.ndarray, col: np.ndarray) -> np.ndarray:  # the node at (row, col), or -1
        wanted = (row - rows.min()) * width + (col - cols.min() + 1)
        at = np.minimum(np.searchsorted(sorted_key, wanted), sorted_key.size - 1)
        return np.where(sorted_key[at] == wanted, order[at], -1)

    odd = rows % 2
    right = index_of(rows, cols + 1)
    above = index_of(rows + 1, cols + odd)
    above_right = index_of(rows + 1, cols + 1 + odd)
    up = np.column_stack([np.arange(rows.size), right, above])
    down = np.column_stack([right, above_right, above])
    return np.vstack([up[(up >= 0).all(axis=1)], down[(down >= 0).all(axis=1)]])


@dataclass(frozen=True)
class Planes:
    """The size function's background triangles as planes: ``corners (t, 3, 2)``, the sizes'
    range ``low, high (t,)`` and their ``values (t, 3)`` at the corners, and ``size = base +
    slope_x * x + slope_y * y`` over each: computed once for all the lattice levels."""

    corners: np.ndarray
    low: np.ndarray
    high: np.ndarray
    base: np.ndarray
    slope_x: np.ndarray
    slope_y: np.ndarray
    values: np.ndarray

    @classmethod
    def of(cls, size: SizeField) -> Planes:
        values = size.values[size.triangles]
        corners = size.points[size.triangles]
        e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
        d1, d2 = values[:, 1] - values[:, 0], values[:, 2] - values[:, 0]
        det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            slope_x = np.where(det != 0, (d1 * e2[:, 1] - d2 * e1[:, 1]) / det, 0.0)
            slope_y = np.where(det != 0, (d2 * e1[:, 0] - d1 * e2[:, 0]) / det, 0.0)
        base = values[:, 0] - slope_x * corners[:, 0, 0] - slope_y * corners[:, 0, 1]
        return cls(corners, row_min(values), row_max(values), base, slope_x, slope_y, values)

    def band_extent(self, reach: np.ndarray, lower: float, upper: float) -> Tuple[np.ndarray, np.ndarray]:
        """``(south, north (r,))``: the extent in y of the part of each triangle ``reach`` where
        the size lies in ``[lower, upper]``: of its corners in that band and of its edges'
        crossings of the two sizes (a long background triangle holds many rows, few in the band)."""
        y = self.corners[reach, :, 1]
        values = self.values[reach]
        inside = (values >= lower) & (values <= upper)
        south = np.where(inside, y, np.inf).min(axis=1)
        north = np.where(inside, y, -np.inf).max(axis=1)
        for i, j in ((0, 1), (1, 2), (2, 0)):
            va, vb, ya, yb = values[:, i], values[:, j], y[:, i], y[:, j]
            for level in (lower, upper):
                with np.errstate(divide="ignore", invalid="ignore"):
                    t = (level - va) / (vb - va)
                crossing = (t >= 0.0) & (t <= 1.0)
                at = ya + np.where(crossing, t, 0.0) * (yb - ya)
                south = np.where(crossing, np.minimum(south, at), south)
                north = np.where(crossing, np.maximum(north, at), north)
        return south, north


def _level_candidates(planes: Planes, spacing: float, lower: float,
                      upper: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(points (c, 2), sizes (c,), rows (c,), cols (c,))``: the nodes of the lattice of ``spacing`` (rows ``spacing *
    sqrt(3) / 2`` apart, every other one shifted half a spacing) where the size function (linear
    in each background triangle of ``planes``) lies in ``[lower, upper)``, each once, with the size there.
    Found row by row in each background triangle: the stretch of the row inside it where the
    size is in the band, so no node outside the band is ever made."""
    nothing = np.zeros((0, 2)), np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    reach = np.flatnonzero((planes.high >= lower) & (planes.low < upper))
    if not reach.size:
        return nothing
    corners = planes.corners[reach]  # (t, 3, 2)
    base, slope_x, slope_y = planes.base[reach], planes.slope_x[reach], planes.slope_y[reach]
    row_step = spacing * math.sqrt(3.0) / 2.0
    south, north = planes.band_extent(reach, lower, min(upper, float(planes.high.max())))
    empty = ~(south <= north)
    south, north = np.where(empty, 0.0, south), np.where(empty, -1.0, north)
    first, last = np.ceil(south / row_step).astype(np.int64), np.floor(north / row_step).astype(np.int64)
    rows_per = np.maximum(last - first + 1, 0)
    tri = np.repeat(np.arange(rows_per.size), rows_per)
    row = first[tri] + np.arange(int(rows_per.sum())) - np.repeat(np.cumsum(rows_per) - rows_per, rows_per)
    y = row * row_step
    # The row's stretch inside the triangle: between its crossings of the triangle's edges.
    left, right = np.full(y.size, np.inf), np.full(y.size, -np.inf)
    for i, j in ((0, 1), (1, 2), (2, 0)):
        a, b = corners[tri, i], corners[tri, j]
        low_y, high_y = np.minimum(a[:, 1], b[:, 1]), np.maximum(a[:, 1], b[:, 1])
        crosses = (y >= low_y) & (y <= high_y) & (high_y > low_y)
        with np.errstate(divide="ignore", invalid="ignore"):
            x = a[:, 0] + (y - a[:, 1]) / (b[:, 1] - a[:, 1]) * (b[:, 0] - a[:, 0])
        left = np.where(crosses, np.minimum(left, x), left)
        right = np.where(crosses, np.maximum(right, x), right)
    # And where the size along it is in the band.
    along = base[tri] + slope_y[tri] * y  # the size at x = 0 on this row
    sx = slope_x[tri]
    with np.errstate(divide="ignore", invalid="ignore"):
        at_lower, at_upper = (lower - along) / sx, (upper - along) / sx
    flat = sx == 0
    band_left = np.where(flat, np.where((along >= lower) & (along < upper), -np.inf, np.inf),
                         np.minimum(at_lower, at_upper))
    band_right = np.where(flat, np.where((along >= lower) & (along < upper), np.inf, -np.inf),
                          np.maximum(at_lower, at_upper))
    left, right = np.maximum(left, band_left), np.minimum(right, band_right)
    shift = 0.5 * (row % 2)
    c0 = np.ceil(left / spacing - shift).astype(np.int64)
    c1 = np.floor(right / spacing - shift).astype(np.int64)
    cols_per = np.where(np.isfinite(left) & np.isfinite(right), np.maximum(c1 - c0 + 1, 0), 0)
    owner = np.repeat(np.arange(cols_per.size), cols_per)
    col = c0[owner] + np.arange(int(cols_per.sum())) - np.repeat(np.cumsum(cols_per) - cols_per, cols_per)
    row = row[owner]
    if row.size == 0:
        return nothing
    key = (row - row.min()) * (int(col.max() - col.min()) + 1) + (col - col.min())
    _, once = np.unique(key, return_index=True)  # a node on an edge two triangles share
    owner, row, col = owner[once], row[once], col[once]
    x, y = (col + 0.5 * (row % 2)) * spacing, row * row_step
    sizes = base[tri[owner]] + slope_x[tri[owner]] * x + slope_y[tri[owner]] * y
    return np.column_stack([x, y]), sizes, row, col
