"""A water domain cut into vertical strips of about equal work, so that Gmsh meshes them on
several cores at once (Gmsh parallelises its 2D meshing over surfaces only, so one surface
keeps one core busy however many there are).

The strips meet along cut lines ``x = c``. Each cut is placed at a quantile of the expected
elements (not of the area: a fine part weighs more), the rings are given a vertex exactly where
they cross it (the nearest vertex moved there when it is less than half an element away and
not a corner, so no element is squeezed and no corner cut off; a cut that would cross a ring
within half an element of a corner is moved aside a little), and each cut segment gets its
vertices at the local element size from one function of its two ends: both strips then hold
the very same seam nodes, and their meshes join into one conforming mesh by those coordinates.
"""

from __future__ import annotations

import math
from typing import List, Optional, Sequence, Tuple

import numpy as np
import shapely

from .sizing import SizeField

SNAP_TURN = 20.0  # degrees: a ring vertex turning more than this is a corner, never moved onto a cut
SNAP = 0.5  # a ring vertex this many local elements from a cut is moved onto it
SHIFT_STEP = 0.2  # of the local element size: how far a cut moves aside per try, when it would squeeze an element
SHIFT_TRIES = 10  # tries each way before a cut stays where it was


def cut_positions(size: SizeField, domain, parts: int) -> List[float]:
    """The x of ``parts - 1`` cuts that share out the expected elements of ``domain`` evenly
    (the background triangles' centroids, weighted by area over the size squared)."""
    x, weight = size.element_density(domain)
    order = np.argsort(x)
    cumulative = np.cumsum(weight[order])
    if cumulative.size == 0 or cumulative[-1] <= 0:
        return []
    targets = cumulative[-1] * np.arange(1, parts) / parts
    return [float(x[order][min(np.searchsorted(cumulative, t), x.size - 1)]) for t in targets]


def _seam_positions(low: float, high: float, x: float, size: SizeField) -> np.ndarray:
    """The y of the vertices strictly between ``low`` and ``high`` on the cut ``x``, spaced at
    the local size (the same numbers for both strips: they depend on the segment alone)."""
    length = high - low
    h = size.at(np.array([[x, 0.5 * (low + high)]]))[0]
    count = int(min(max(math.ceil(8.0 * length / max(h, 1e-12)), 2), 200_000))
    y = np.linspace(low, high, count)
    inverse = 1.0 / size.at(np.column_stack([np.full(count, x), y]))
    elements = np.concatenate([[0.0], np.cumsum(0.5 * (inverse[1:] + inverse[:-1]) * np.diff(y))])
    pieces = max(int(round(float(elements[-1]))), 1)
    return np.interp(np.arange(1, pieces) * (float(elements[-1]) / pieces), elements, y)


def _ring_with_cut_vertices(coords: np.ndarray, x: float, size: SizeField) -> np.ndarray:
    """``coords (k, 2)`` (an open ring) with a vertex exactly on ``x`` wherever an edge crosses
    it: the nearer end moved there when within SNAP elements, else a vertex added."""
    out: List[np.ndarray] = []
    k = coords.shape[0]
    ring = coords.copy()
    moved = np.zeros(k, dtype=bool)
    for i in range(k):
        a, b = ring[i], ring[(i + 1) % k]
        out.append(a)
        da, db = a[0] - x, b[0] - x
        if da == 0.0 or db == 0.0 or (da > 0) == (db > 0):
            continue
        t = da / (da - db)
        point = np.array([x, a[1] + t * (b[1] - a[1])])
        h = float(size.at(point[None, :])[0])
        if np.hypot(*(point - a)) < SNAP * h and not moved[i] and _straight(ring, i):
            out[-1] = point
            moved[i] = True
        elif np.hypot(*(point - b)) < SNAP * h and (i + 1) % k != 0 and _straight(ring, (i + 1) % k):
            ring[(i + 1) % k] = point
            moved[(i + 1) % k] = True
        else:
            out.append(point)
    return np.asarray(out)


def _crossings(ring: np.ndarray, x: float, size: SizeField) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(i, point (c, 2), h (c,))``: the edges ``i`` (from vertex i to i + 1) of the open ring
    ``ring (k, 2)`` that cross the cut ``x`` strictly between their ends, where, and the local
    element size there."""
    following = np.roll(ring, -1, axis=0)
    da, db = ring[:, 0] - x, following[:, 0] - x
    i = np.flatnonzero((da != 0.0) & (db != 0.0) & ((da > 0) != (db > 0)))
    t = da[i] / (da[i] - db[i])
    point = ring[i] + t[:, None] * (following[i] - ring[i])
    return i, point, size.at(point) if i.size else np.empty(0)


def _turns(ring: np.ndarray, i: np.ndarray) -> np.ndarray:
    """``(c,)`` degrees the open ring ``ring (k, 2)`` turns by at its vertices ``i``."""
    before = ring[i] - ring[i - 1]
    after = ring[(i + 1) % ring.shape[0]] - ring[i]
    cross = np.abs(before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0])
    return np.degrees(np.arctan2(cross, (before * after).sum(axis=1)))


def _squeezes(rings: Sequence[np.ndarray], x: float, size: SizeField) -> Tuple[bool, float]:
    """``(squeezes, h)``: whether the cut ``x`` crosses a ring within SNAP elements of a corner
    (a vertex that may not move onto it, so an edge far shorter than an element would be left
    beside it), and the smallest element size where it crosses (inf where it crosses nothing)."""
    smallest = np.inf
    for ring in rings:
        i, point, h = _crossings(ring, x, size)
        if i.size == 0:
            continue
        smallest = min(smallest, float(h.min()))
        ahead = (i + 1) % ring.shape[0]
        near_start = np.hypot(*(point - ring[i]).T) < SNAP * h
        near_end = np.hypot(*(point - ring[ahead]).T) < SNAP * h
        if ((near_start & (_turns(ring, i) >= SNAP_TURN)) | (near_end & (_turns(ring, ahead) >= SNAP_TURN))).any():
            return True, smallest
    return False, smallest


def _clear_of_corners(rings: Sequence[np.ndarray], x: float, size: SizeField) -> float:
    """``x``, or the nearest cut SHIFT_STEP local elements apart (up to SHIFT_TRIES each way)
    that crosses no ring beside a corner."""
    squeezes, h = _squeezes(rings, x, size)
    if not squeezes or not np.isfinite(h):
        return x
    for step in range(1, SHIFT_TRIES + 1):
        for candidate in (x + step * SHIFT_STEP * h, x - step * SHIFT_STEP * h):
            if not _squeezes(rings, candidate, size)[0]:
                return float(candidate)
    return x


def _straight(ring: np.ndarray, i: int) -> bool:
    """Whether the ring turns by less than SNAP_TURN degrees at vertex ``i``: a corner (an
    island's, a land spike's tip) is never moved onto a cut, which would cut it off."""
    return bool(_turns(ring, np.array([i]))[0] < SNAP_TURN)


def _with_seams(polygon, cuts: Sequence[float], size: SizeField):
    """``polygon`` with every edge along a cut subdivided by :func:`_seam_positions`."""
    def densified(coords: np.ndarray) -> np.ndarray:
        closed = coords[:-1]
        out: List[np.ndarray] = []
        for i in range(closed.shape[0]):
            a, b = closed[i], closed[(i + 1) % closed.shape[0]]
            out.append(a[None, :])
            if a[0] == b[0] and a[0] in cuts and a[1] != b[1]:
                y = _seam_positions(min(a[1], b[1]), max(a[1], b[1]), float(a[0]), size)
                y = y if b[1] > a[1] else y[::-1]
                out.append(np.column_stack([np.full(y.size, a[0]), y]))
        return np.concatenate(out)

    parts = []
    for part in getattr(polygon, "geoms", [polygon]):
        if part.geom_type != "Polygon" or part.is_empty:
            continue
        shell = densified(np.asarray(part.exterior.coords)[:, :2])
        holes = [densified(np.asarray(r.coords)[:, :2]) for r in part.interiors]
        parts.append(shapely.Polygon(shell, holes))
    return parts


def strips(domain, size: SizeField, parts: int) -> Optional[Tuple[List[list], List[float]]]:
    """``(strips, cuts)``: ``domain`` (a resampled (Multi)Polygon) as ``parts`` lists of
    polygons, one list per vertical strip, joined along the cuts (their x) by identical seam
    vertices; None where the domain will not cut cleanly (the caller then meshes it whole)."""
    cuts = sorted(set(cut_positions(size, domain, parts)))
    if not cuts:
        return None
    part_rings = [[np.asarray(ring.coords)[:-1, :2] for ring in (part.exterior, *part.interiors)]
                  for part in getattr(domain, "geoms", [domain])]
    cuts = sorted(set(_clear_of_corners([r for rings in part_rings for r in rings], x, size) for x in cuts))
    polygons = []
    for rings in part_rings:
        for x in cuts:
            rings = [_ring_with_cut_vertices(ring, x, size) for ring in rings]
        polygons.append(shapely.Polygon(rings[0], rings[1:]))
    cut_domain = shapely.MultiPolygon(polygons) if len(polygons) > 1 else polygons[0]
    if not cut_domain.is_valid:
        return None
    west, south, east, north = shapely.bounds(cut_domain)
    edges = [west - 1.0] + cuts + [east + 1.0]
    out = []
    for left, right in zip(edges[:-1], edges[1:]):
        piece = shapely.intersection(cut_domain, shapely.box(left, south - 1.0, right, north + 1.0))
        out.append(_with_seams(piece, cuts, size))
    if not all(out) or not all(p.is_valid for strip in out for p in strip):
        return None
    return out, cuts


def joined(pieces: Sequence[Tuple[np.ndarray, np.ndarray]], cuts: Sequence[float]) -> Tuple[np.ndarray, np.ndarray]:
    """``(nodes (N, 2), triangles (M, 3))``: the meshes of the strips as one, each seam node
    (exactly on a cut) once. A ``ValueError`` when the seams do not match."""
    nodes = np.concatenate([n for n, _ in pieces])
    offsets = np.cumsum([0] + [n.shape[0] for n, _ in pieces])
    triangles = np.concatenate([t + offsets[k] for k, (_, t) in enumerate(pieces)])
    on_cut = np.isin(nodes[:, 0], np.asarray(cuts))
    index = np.arange(nodes.shape[0])
    seam = np.flatnonzero(on_cut)
    _, first, inverse = np.unique(nodes[seam], axis=0, return_index=True, return_inverse=True)
    index[seam] = seam[first][inverse.ravel()]
    counts = np.bincount(inverse.ravel())
    keep = np.ones(nodes.shape[0], dtype=bool)
    keep[seam] = index[seam] == seam
    renumber = np.cumsum(keep) - 1
    triangles = renumber[index[triangles]]
    if (counts > 2).any():
        raise ValueError("the strips' seams did not match")
    return nodes[keep], triangles
