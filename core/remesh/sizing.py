"""The size function of a model-ready mesh: the element size the modeller asks for, given at the
nodes of a background triangulation and linear inside its triangles (what Gmsh's PostView field
reads).

The background nodes are the soundings, points along the shore (spaced at half the minimum size,
so thin water is resolved however large the domain) and the centres of the water's medial disks.
The size at a node is the smallest of: the base size (constant, the local spacing of the data,
or growing with the square root of the depth, as wave- and Courant-based sizing do), the shore
size at the shore when one is asked for, and the local width of the water over the number of
elements wanted across it (a feature size, as OceanMesh2D's: here the width at a place is the
diameter of the widest disk in the water that covers it, so a bend, a corner or a jagged shore
is not taken for a channel); bounded by a minimum and a maximum, then graded: h(v) <= h(u) +
grading * |uv| along the background edges (one Dijkstra run from every node at once), so that
neighbouring elements differ by at most about ``grading``.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np
import shapely
from scipy.spatial import cKDTree

from ..progress import Progress, as_progress
from ..topology import unique_edges
from .smoothing import circumcentres

SIZE_MODES = ("constant", "data", "depth")
ACROSS_SPREAD = 120.0  # degrees: a disk whose shore contacts span less is in a corner (of 60 degrees or more), not across water
SAMPLES_PER_MIN_SIZE = 2  # shore samples per minimum element size: thin water is resolved at that scale
GRADING_MARGIN = 0.75  # the size function is graded by this times the grading asked (Gmsh's own scatter on top)
CHANNEL_MARGIN = 1.25  # Gmsh's elements come out up to ~20% over the size asked: ask that much less across channels
MAX_SHORE_SAMPLES = 2_000_000  # beyond this the shore is sampled more coarsely (and the log says so)
TAIL_ROUNDS = 8  # rounds of the disk walk before the points still walking are finished at once
TAIL_POINTS = 100_000  # when fewer than this many are
FINISH_DISKS = 65_536  # wet disks asked at a time in that finish (its pairs' memory)
MAX_WALK_STEPS = 100_000  # a walk to a point's triangle never takes this many steps in a Delaunay triangulation


@dataclass(frozen=True)
class SizeField:
    """Element sizes ``values (b,)`` at the nodes ``points (b, 2)`` of the background
    ``triangles (t, 3)`` (counter-clockwise), linear inside each triangle."""

    points: np.ndarray
    triangles: np.ndarray
    values: np.ndarray

    @functools.cached_property
    def one_size(self) -> Optional[float]:
        """The one size, where every node has it; else None."""
        return float(self.values[0]) if self.values.size and (self.values == self.values[0]).all() else None

    @functools.cached_property
    def _locator(self):
        from .depths import Locator

        return Locator(self.points, self.triangles)

    def at(self, xy: np.ndarray) -> np.ndarray:
        """``(q,)``: the size at ``xy (q, 2)``; the nearest node's outside the triangles."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        if self.one_size is not None:  # a constant size (MIN_SIZE = MAX_SIZE): no point to locate
            return np.full(xy.shape[0], self.one_size)
        element, weights = self._locator.locate(xy)
        out = np.empty(xy.shape[0])
        inside = element >= 0
        out[inside] = (weights[inside] * self.values[self.triangles[element[inside]]]).sum(axis=1)
        if (~inside).any():
            _, nearest = self._locator.tree.query(xy[~inside], k=1)
            out[~inside] = self.values[nearest]
        return out

    def element_density(self, domain) -> Tuple[np.ndarray, np.ndarray]:
        """``(centroid x (w,), weight (w,))`` of the background triangles whose centroid is in
        ``domain``: each one's area over its mean size squared, which is proportional to the
        elements it asks for (an equilateral triangle of size h has an area of sqrt(3)/4 h^2)."""
        corners = self.points[self.triangles]
        centroid = corners.mean(axis=1)
        shapely.prepare(domain)
        wet = shapely.contains_xy(domain, centroid[:, 0], centroid[:, 1])
        a, b, c = corners[wet, 0], corners[wet, 1], corners[wet, 2]
        area = 0.5 * np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
        h = self.values[self.triangles[wet]].mean(axis=1)
        return centroid[wet, 0], area / (h * h)


def ring_arrays(domain):
    """Every ring of ``domain`` as a closed ``(p + 1, 2)`` array (shells and holes)."""
    for part in getattr(domain, "geoms", [domain]):
        yield np.asarray(part.exterior.coords)[:, :2]
        for ring in part.interiors:
            yield np.asarray(ring.coords)[:, :2]


def shore_samples(domain, spacing: float) -> Tuple[np.ndarray, float]:
    """``(points (s, 2), spacing)``: points along every ring of ``domain``, at most ``spacing``
    apart (more coarsely where that would exceed MAX_SHORE_SAMPLES), every vertex included."""
    length = float(shapely.length(shapely.boundary(domain)))
    spacing = max(spacing, length / MAX_SHORE_SAMPLES)
    chunks = []
    for coords in ring_arrays(domain):
        start, end = coords[:-1], coords[1:]
        pieces = np.maximum(np.ceil(np.hypot(*(end - start).T) / spacing).astype(np.int64), 1)
        segment = np.repeat(np.arange(start.shape[0]), pieces)
        step = np.arange(segment.size) - np.repeat(np.cumsum(pieces) - pieces, pieces)
        t = (step / pieces[segment])[:, None]
        chunks.append(start[segment] + t * (end[segment] - start[segment]))
    return np.concatenate(chunks), spacing


@dataclass(frozen=True)
class ShoreDisks:
    """The empty circles of the Delaunay triangulation of the shore samples: per triangle its
    circumcentre ``centres (t, 2)``, radius ``radii (t,)``, whether the centre lies in the
    water (``wet (t,)``: then it is a disk in the water touching the shore at three places; the
    wet centres trace the medial axis) and whether those places span ACROSS_SPREAD of it or more
    (``across (t,)``: a disk between opposite shores, not in a corner or a bay). ``points (s, 2)``
    (the samples less ``origin``), ``triangles (t, 3)`` and ``neighbours (t, 3)`` (across the
    edge opposite each corner, -1 outside): the triangulation, for :meth:`locate`."""

    points: np.ndarray
    triangles: np.ndarray
    neighbours: np.ndarray
    origin: np.ndarray
    centres: np.ndarray
    radii: np.ndarray
    wet: np.ndarray
    across: np.ndarray
    domain: object = None

    def locate(self, local: np.ndarray) -> np.ndarray:
        """``(b,)``: the triangle holding each of ``local (b, 2)`` (less ``origin``), -1 outside
        them all: a walk from the triangle of the nearest centroid across the edge the point lies
        furthest beyond, all points a step at a time (such a walk ends in a Delaunay
        triangulation)."""
        xy, triangles, neighbours = self.points, self.triangles, self.neighbours
        centroids = (xy[triangles[:, 0]] + xy[triangles[:, 1]] + xy[triangles[:, 2]]) / 3.0
        current = cKDTree(centroids).query(local, k=1, workers=-1)[1]
        found = np.full(local.shape[0], -1, dtype=np.int64)
        span = float(np.ptp(xy, axis=0).max()) or 1.0
        tolerance = 1e-12 * span * span  # twice an area: a point on an edge is inside both triangles
        todo = np.arange(local.shape[0])
        for _ in range(MAX_WALK_STEPS):
            if todo.size == 0:
                break
            t = current[todo]
            p = local[todo]
            corners = xy[triangles[t]]  # (k, 3, 2), counter-clockwise
            beyond = np.empty((t.size, 3))  # how far p lies outside the edge opposite each corner
            for k in range(3):
                a, b = corners[:, (k + 1) % 3], corners[:, (k + 2) % 3]
                beyond[:, k] = (b[:, 1] - a[:, 1]) * (p[:, 0] - a[:, 0]) - (b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1])
            worst = np.argmax(beyond, axis=1)
            inside = beyond[np.arange(t.size), worst] <= tolerance
            found[todo[inside]] = t[inside]
            step = neighbours[t[~inside], worst[~inside]]
            moving = todo[~inside]
            current[moving] = step
            todo = moving[step >= 0]  # a step out of the hull: the point lies outside every triangle
        if todo.size:  # never seen; a last resort rather than a wrong answer
            from scipy.spatial import Delaunay

            found[todo] = Delaunay(xy).find_simplex(local[todo])
        return found


def shore_disks(samples: np.ndarray, domain, progress: Optional[Progress] = None) -> ShoreDisks:
    """The :class:`ShoreDisks` of the shore ``samples (s, 2)`` of ``domain``: their Delaunay
    triangulation by PythonCDT where it is installed (shore samples lie in long straight runs,
    Qhull's slowest input: 76,000 of a raster's contour in 9.9 s against 0.06 s), else Qhull."""
    from ..engine import delaunay, resolve

    origin = samples.mean(axis=0)
    local = np.unique(samples - origin, axis=0)  # a vertex shared by two rings, once
    triangles, neighbours = delaunay(local, resolve("auto"))
    centres, radii = circumcentres(local[triangles[:, 0]], local[triangles[:, 1]], local[triangles[:, 2]])
    finite = radii > 0
    across = _contact_spread(local[triangles], centres) >= ACROSS_SPREAD
    centres = centres + origin
    shapely.prepare(domain)
    wet = finite & as_progress(progress).during(shapely.contains_xy, domain, centres[:, 0], centres[:, 1])
    return ShoreDisks(points=local, triangles=triangles, neighbours=neighbours, origin=origin, centres=centres,
                      radii=radii, wet=wet, across=across, domain=domain)


def _contact_spread(corners: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """``(t,)`` degrees: the arc of each circle (centre ``centres (t, 2)``) that holds its three
    shore contacts ``corners (t, 3, 2)`` (360 less the widest gap between them): 180 across a
    channel, 180 - angle in a corner of the shore."""
    angles = np.sort(np.degrees(np.arctan2(corners[:, :, 1] - centres[:, None, 1], corners[:, :, 0] - centres[:, None, 0])),
                     axis=1)
    gaps = np.column_stack([np.diff(angles, axis=1), angles[:, 0] + 360.0 - angles[:, 2]])
    return 360.0 - gaps.max(axis=1)


def channel_disks(domain, narrowest: float, spacing: float, progress: Optional[Progress] = None) -> ShoreDisks:
    """The :class:`ShoreDisks` of ``domain`` without its water narrower than ``narrowest`` (a
    morphological opening): the rule of elements across applies to wider channels only, and a
    shore that is jagged at the scale of the soundings (each notch a tiny disk) would otherwise
    shrink the elements all along it."""
    radius = 0.5 * narrowest
    opened = as_progress(progress).during(lambda: shapely.make_valid(shapely.buffer(shapely.buffer(domain, -radius),
                                                                                   radius)))
    if shapely.is_empty(opened):
        opened = domain
    samples, _ = shore_samples(opened, spacing)
    return shore_disks(samples, opened, progress)


def widest_covering(points: np.ndarray, disks: ShoreDisks, value: np.ndarray, cap: float,
                    progress: Optional[Progress] = None, also: Optional[np.ndarray] = None):
    """``(b,)``: at each of ``points (b, 2)``, the largest ``value (t,)`` of the wet disks that
    cover it (0 where none does), or inf once one of ``cap`` or more does; with ``also (t,)``,
    ``(that, (b,) the largest of also over the same disks)``, in the same walk.

    The disks covering a point are the triangles whose circumcircle holds it: a connected set
    round the triangle it lies in (the cavity of a Delaunay insertion), walked in rounds for all
    points at once, a point leaving the walk as soon as a wide disk covers it. The points still
    walking after TAIL_ROUNDS, once fewer than TAIL_POINTS, are finished at once
    (:func:`_finish_walk`): the same disks, without a round per layer of a long chain.
    """
    local = points - disks.origin
    start = disks.locate(local)
    best = np.zeros(points.shape[0])
    best_also = np.zeros(points.shape[0]) if also is not None else None
    wide = np.zeros(points.shape[0], dtype=bool)
    inside = np.flatnonzero(start >= 0)
    count = disks.triangles.shape[0]
    centre = disks.centres - disks.origin
    squared = disks.radii ** 2 * (1 + 1e-9) + 1e-12
    # A breadth-first walk: the pairs met one round back and this round are all a new pair can
    # repeat (neighbours of a layer lie in the layers beside it), so each round costs its size.
    progress = as_progress(progress)
    previous = np.empty(0, dtype=np.int64)
    current = np.unique(inside * count + start[inside])
    rounds = 0
    while current.size:
        rounds += 1
        progress.report(1.0 - 0.5 ** (rounds / 8.0))
        point, triangle = current // count, current % count
        if rounds > TAIL_ROUNDS and np.count_nonzero(point[1:] != point[:-1]) < TAIL_POINTS:
            # The points still walking follow long chains of thin disks (the dry slivers of a
            # straight shore's samples), a layer a round: their wet disks are found at once.
            _finish_walk(np.unique(point), local, centre, squared, disks.wet, value, cap, best, wide, also, best_also)
            break
        wet = disks.wet[triangle]
        np.maximum.at(best, point[wet], value[triangle[wet]])
        if also is not None:
            np.maximum.at(best_also, point[wet], also[triangle[wet]])
        wide[point[wet & (value[triangle] >= cap)]] = True
        going = ~wide[point]
        point, triangle = np.repeat(point[going], 3), disks.neighbours[triangle[going]].ravel()
        valid = triangle >= 0
        point, triangle = point[valid], triangle[valid]
        holds = ((local[point] - centre[triangle]) ** 2).sum(axis=1) <= squared[triangle]
        following = np.unique(point[holds] * count + triangle[holds])
        following = following[~np.isin(following, current, assume_unique=True)]
        following = following[~np.isin(following, previous, assume_unique=True)]
        previous, current = current, following
    best[wide] = np.inf
    return best if also is None else (best, best_also)


def _finish_walk(remaining: np.ndarray, local: np.ndarray, centre: np.ndarray, squared: np.ndarray,
                 wet: np.ndarray, value: np.ndarray, cap: float, best: np.ndarray, wide: np.ndarray,
                 also: Optional[np.ndarray], best_also: Optional[np.ndarray]) -> None:
    """:func:`widest_covering`'s answer for the points ``remaining (r,)`` still walking: every wet
    disk whose circle holds one (a KD-tree of those points, asked round each wet disk's centre,
    FINISH_DISKS disks at a time), by the walk's own test; ``best``, ``wide`` and ``best_also``
    are updated in place."""
    wet_disks = np.flatnonzero(wet)
    if wet_disks.size == 0 or remaining.size == 0:
        return
    tree = cKDTree(local[remaining])
    for begin in range(0, wet_disks.size, FINISH_DISKS):
        disk = wet_disks[begin:begin + FINISH_DISKS]
        found = tree.query_ball_point(centre[disk], np.sqrt(squared[disk]) * (1.0 + 1e-9), workers=-1)
        lengths = np.fromiter(map(len, found), dtype=np.int64, count=found.size)
        total = int(lengths.sum())
        if total == 0:
            continue
        owner = np.repeat(disk, lengths)
        point = remaining[np.fromiter(itertools.chain.from_iterable(found), dtype=np.int64, count=total)]
        del found
        holds = ((local[point] - centre[owner]) ** 2).sum(axis=1) <= squared[owner]
        point, owner = point[holds], owner[holds]
        if point.size == 0:
            continue
        order = np.argsort(point, kind="stable")
        point, owner = point[order], owner[order]
        starts = np.flatnonzero(np.r_[True, point[1:] != point[:-1]])
        at = point[starts]
        best[at] = np.maximum(best[at], np.maximum.reduceat(value[owner], starts))
        if also is not None:
            best_also[at] = np.maximum(best_also[at], np.maximum.reduceat(also[owner], starts))
        wide[point[value[owner] >= cap]] = True


def width_limit(points: np.ndarray, disks: ShoreDisks, elements: int, cap: float,
                progress: Optional[Progress] = None) -> np.ndarray:
    """``(b,)``: the size that puts ``elements`` across the water at each of ``points (b, 2)``;
    inf where the water is ``cap`` wide or more.

    The width at the centre of a disk is the diameter of the widest disk covering that centre
    (so the small disks in the notches of a jagged shore, which lie inside a bigger one, take its
    width); a disk whose centre no disk across the water covers (only disks whose shore contacts
    span less than ACROSS_SPREAD: a corner, a bay) is in no channel, and makes the points it
    covers wide. The width at a point is the largest width at the centres of the disks that
    cover it.
    """
    diameter = 2.0 * disks.radii
    across = np.where(disks.across, diameter, 0.0)
    at_centres = diameter.copy()  # a disk cap wide or more makes every point it covers wide anyway
    small = disks.wet & (diameter < cap)
    progress = as_progress(progress)
    widest, widest_across = widest_covering(disks.centres[small], disks, diameter, cap, progress.step(0.0, 0.5),
                                            also=across)
    at_centres[small] = np.where(widest_across > 0, widest, np.inf)  # no disk across the water reaches it
    width = widest_covering(points, disks, np.where(disks.wet, at_centres, 0.0), cap, progress.step(0.5, 1.0))
    out = np.full(points.shape[0], np.inf)
    narrow = np.isfinite(width) & (width > 0)
    out[narrow] = width[narrow] / (elements * CHANNEL_MARGIN)
    return out


def narrow_water_limit(points: np.ndarray, domain, shore: np.ndarray, wide, narrowest: float,
                       min_size: float, progress: Optional[Progress] = None) -> np.ndarray:
    """``(b,)``: at the ``points (b, 2)`` outside ``wide`` (``domain`` without its water
    narrower than ``narrowest``, where the rule of elements across applies), the size that puts
    one element across the water of ``domain`` (``shore (s, 2)``: samples of its rings), never
    under ``min_size``; inf elsewhere. Without it a channel too narrow for that rule took the
    size of the open water round it, and its resampled shore cut across the land."""
    out = np.full(points.shape[0], np.inf)
    progress = as_progress(progress)
    around = progress.during(shapely.buffer, wide, 1e-3 * min_size)  # its own shore is not narrow water
    shapely.prepare(around)
    narrow = ~shapely.contains_xy(around, points[:, 0], points[:, 1])
    if narrow.any():
        # The shore within that width of the narrow water is all its disks need.
        near, _ = cKDTree(points[narrow]).query(shore, k=1, distance_upper_bound=narrowest, workers=-1)
        local = shore[np.isfinite(near)]
        if local.shape[0] >= 3:
            disks = shore_disks(local, domain)
            out[narrow] = np.maximum(width_limit(points[narrow], disks, 1, narrowest, progress), min_size)
    return out


def graded(points: np.ndarray, triangles: np.ndarray, sizes: np.ndarray, grading: float) -> np.ndarray:
    """``(b,)``: ``sizes`` lowered until h(v) <= h(u) + grading * |uv| along every path of edges
    of ``triangles`` (a Dijkstra run from a source joined to every node by its own size)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    n = points.shape[0]
    pairs = unique_edges(triangles)
    length = grading * np.hypot(*(points[pairs[:, 0]] - points[pairs[:, 1]]).T) + 1e-12
    source = np.full(n, n)
    rows = np.concatenate([pairs[:, 0], pairs[:, 1], source])
    cols = np.concatenate([pairs[:, 1], pairs[:, 0], np.arange(n)])
    weights = np.concatenate([length, length, np.maximum(sizes, 1e-12)])
    graph = coo_matrix((weights, (rows, cols)), shape=(n + 1, n + 1)).tocsr()
    return np.minimum(dijkstra(graph, directed=True, indices=n)[:n], sizes)


def size_field(domain, *, mode: str = "constant", element_size: float, min_size: float, max_size: float,
               grading: float = 0.25, channel_elements: int = 3, shore_size: float = 0.0,
               soundings: Optional[np.ndarray] = None, spacing: Optional[np.ndarray] = None,
               progress: Optional[Progress] = None) -> Tuple[SizeField, str]:
    """``(field, note)``: the size function over ``domain`` (shapely (Multi)Polygon, metres),
    and a note for the log where the shore had to be sampled more coarsely than asked.

    ``mode``: ``"constant"`` (``element_size`` everywhere), ``"data"`` (the local ``spacing
    (n,)`` of the ``soundings (n, 3)`` x, y, depth positive down, at the nearest sounding),
    ``"depth"`` (``element_size`` at the median depth, growing with the square root of the
    depth; shallower water finer, dry ground at the minimum). ``shore_size`` > 0: that size at
    the shore, growing away from it by ``grading``. ``channel_elements`` elements across water
    narrower than that many maximum sizes. Bounded by ``min_size`` and ``max_size``, then graded.
    ``progress`` hears of each stage (and may cancel between them).
    """
    progress = as_progress(progress)
    if mode not in SIZE_MODES:
        raise ValueError(f"unknown size mode {mode!r}; choose one of {', '.join(SIZE_MODES)}")
    if not (0 < min_size <= max_size and math.isfinite(max_size)):
        raise ValueError(f"the minimum element size ({min_size:g} m) must be positive and at most the maximum "
                         f"({max_size:g} m)")
    if mode != "constant" and (soundings is None or soundings.shape[0] == 0):
        raise ValueError(f"the size mode {mode!r} needs the soundings")
    if min_size == max_size:  # one size: no channel or narrow water can change it, so none is looked for
        channel_elements = 0
    wanted = min_size / SAMPLES_PER_MIN_SIZE
    shore, used = shore_samples(domain, wanted)
    progress.report(0.1)
    note = "" if used <= wanted * (1 + 1e-9) else (
        f"the shore is sampled every {used:.3g} m (not {wanted:.3g} m) to keep the size function under "
        f"{MAX_SHORE_SAMPLES} shore points: water narrower than about {2 * used:.3g} m is not resolved")
    cap = channel_elements * max_size  # water at least this wide takes any size up to the maximum
    parts = [shore]
    if channel_elements > 0:
        disks = channel_disks(domain, channel_elements * min_size, wanted, progress.step(0.1, 0.35))
        progress.report(0.4)
        parts.append(disks.centres[disks.wet & (disks.radii < 0.5 * cap)])  # the size across narrow water
    if soundings is not None:
        parts.append(soundings[:, :2])
    points = np.concatenate(parts)
    _, first = np.unique(points, axis=0, return_index=True)  # a sounding on a ring vertex, twice
    points = points[np.sort(first)]
    if mode == "constant":
        sizes = np.full(points.shape[0], float(element_size))
    else:
        _, nearest = cKDTree(soundings[:, :2]).query(points, k=1, workers=-1)
        if mode == "data":
            if spacing is None:
                raise ValueError("the size mode 'data' needs the spacing of the soundings")
            sizes = np.asarray(spacing, dtype=np.float64)[nearest]
        else:
            depth = soundings[nearest, 2]
            wet = soundings[:, 2][soundings[:, 2] > 0]
            reference = float(np.median(wet)) if wet.size else 1.0
            sizes = element_size * np.sqrt(np.clip(depth, 0.0, None) / reference)
    if shore_size > 0:
        on_shore = cKDTree(shore).query(points, k=1, workers=-1)[0] <= 1e-9 * max(min_size, 1.0)
        sizes = np.where(on_shore, np.minimum(sizes, shore_size), sizes)
    sizes = np.clip(sizes, min_size, max_size)
    if channel_elements > 0:
        sizes = np.minimum(sizes, np.maximum(width_limit(points, disks, channel_elements, cap, progress.step(0.4, 0.65)),
                                             min_size))
        progress.report(0.65)
        sizes = np.minimum(sizes, narrow_water_limit(points, domain, shore, disks.domain,
                                                     channel_elements * min_size, min_size, progress.step(0.65, 0.75)))
    progress.report(0.8)
    from ..triangulate import triangulate

    triangulation = triangulate(points)
    triangles = triangulation.triangles
    progress.report(0.9)
    values = graded(points, triangles, sizes, grading * GRADING_MARGIN)
    progress.report(1.0)
    return SizeField(points=points, triangles=triangles, values=values), note
