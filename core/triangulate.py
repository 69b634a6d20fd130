"""Step 4 of CHETN-VI-47: Delaunay triangulation of the nodes (PythonCDT, or scipy's Qhull)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

import numpy as np
from scipy.spatial import cKDTree

from . import engine as engines
from .topology import bounds, box_side, over_blocks, signed_areas, spatial_order

# Nodes closer than this fraction of the extent coincide "to within rounding": the first (in
# x, y order) is meshed, the rest are reported. Qhull alone would leave them out below about
# 1e-14; PythonCDT's exact predicates would mesh them into needle triangles. Merging them first
# gives both engines the same points.
COINCIDENT_TOLERANCE = 1e-12


@dataclass(frozen=True)
class Triangulation:
    """``triangles (m, 3) int64``: counter-clockwise, indices into the points given, none of zero
    area. ``neighbours (m, 3) int64``: the triangle across the edge opposite each corner, -1 on
    the outside. ``left_out (c,) int64``: points left out as coincident with another to within
    rounding. ``degenerate (z,) int64``: points whose only triangles had zero area. ``engine``:
    the engine that ran (``"pythoncdt"`` or ``"qhull"``). ``tree``: a KD-tree of the points in
    the canonical ``order (n,)`` (``tree.data`` is ``xy[order]`` shifted to its centre), built
    once and reused by the steps after."""

    triangles: np.ndarray
    left_out: np.ndarray
    degenerate: np.ndarray
    neighbours: np.ndarray = None
    engine: str = "qhull"

    def describe(self) -> str:
        """The log line of this step."""
        return f"triangulation ({engines.describe(self.engine)}): {self.triangles.shape[0]} triangles"


def centre_of(xy: np.ndarray) -> np.ndarray:
    """``(2,)``: the centre of the bounding box, to shift by before any geometry."""
    low, high = bounds(xy)
    return 0.5 * (low + high)


def coincident(tree: cKDTree) -> np.ndarray:
    """``(n,) bool``: points of ``tree.data`` (in canonical order) within COINCIDENT_TOLERANCE
    of the extent of an earlier point."""
    local = tree.data
    extent = box_side(local)
    pairs = tree.query_pairs(COINCIDENT_TOLERANCE * extent, output_type="ndarray")
    later = np.zeros(local.shape[0], dtype=bool)
    if pairs.size:
        later[pairs.max(axis=1)] = True
    return later


def _shortest_edge(local: np.ndarray, triangles: np.ndarray) -> float:
    """The length of the shortest edge of ``triangles (m, 3)`` over ``local (n, 2)``."""
    x, y = local[:, 0], local[:, 1]

    def block(start: int, stop: int) -> float:  # by blocks: 0.24 -> 0.05 s at a million nodes
        part = triangles[start:stop]
        return min(float(((x[part[:, a]] - x[part[:, b]]) ** 2 + (y[part[:, a]] - y[part[:, b]]) ** 2).min())
                   for a, b in ((0, 1), (1, 2), (2, 0)))

    return min(over_blocks(block, triangles.shape[0]), default=np.inf) ** 0.5


def triangulate(xy: np.ndarray, engine: str = "auto", *, ordered: bool = False) -> Triangulation:
    """Delaunay triangulation of ``xy (n, 2)`` (distinct points, not all on one line), in a
    canonical order of the points, so the same point set always gives the same triangles.

    Coordinates are shifted to their centre first: projected coordinates are ~1e6 m, and the
    engines lose digits on large offsets. ``engine``: ``"auto"`` (PythonCDT where installed),
    ``"pythoncdt"`` or ``"qhull"``. ``ordered``: ``xy`` is already in the canonical order of
    :func:`spatial_order`, which the pipeline sorts its nodes into once.
    """
    name = engines.resolve(engine)
    # Cocircular points (grids) triangulate by input order: give the engine the points in a
    # canonical order (along a space-filling curve, ties by x, y) so that the mesh depends on the
    # point set alone.
    order = None if ordered else spatial_order(xy)
    local = xy - centre_of(xy) if ordered else (xy - centre_of(xy))[order]
    extent = box_side(local)
    triangles, neighbours = engines.delaunay(local, name)
    # Two points within the tolerance are joined by a Delaunay edge (a nearest neighbour always
    # is): look for the rare coincident pairs only when there is such an edge, or when the
    # engine left a point out (Qhull does so by its own, other rule).
    if _shortest_edge(local, triangles) <= COINCIDENT_TOLERANCE * extent or \
            np.count_nonzero(np.bincount(triangles.ravel(), minlength=local.shape[0])) < local.shape[0]:
        kept = np.flatnonzero(~coincident(cKDTree(local)))
        triangles, neighbours = engines.delaunay(local[kept], name)
        triangles = kept[triangles]
    if order is not None:
        triangles = order[triangles]
    return _without_flat(xy, triangles, neighbours, name)


def _without_flat(xy: np.ndarray, triangles: np.ndarray, neighbours: np.ndarray, name: str) -> Triangulation:
    """The Triangulation of ``triangles`` over ``xy (n, 2)`` without zero-area triangles."""
    local = xy - centre_of(xy)
    extent = box_side(local)
    areas = signed_areas(local, triangles)
    # Zero area relative to the local scale: an engine can return flat triangles on collinear nodes.
    flat = areas <= 1e-14 * extent * extent
    used = np.zeros(xy.shape[0], dtype=bool)
    used[triangles.ravel()] = True
    if flat.any():
        good = triangles[~flat]
        renumber = np.full(triangles.shape[0] + 1, -1, dtype=np.int64)  # last slot: the engines' -1
        renumber[np.flatnonzero(~flat)] = np.arange(good.shape[0])
        good_neighbours = renumber[neighbours[~flat]]
    else:
        good, good_neighbours = triangles, neighbours
    still_used = np.zeros(xy.shape[0], dtype=bool)
    still_used[good.ravel()] = True
    return Triangulation(triangles=good, left_out=np.flatnonzero(~used), degenerate=np.flatnonzero(used & ~still_used),
                         neighbours=good_neighbours, engine=name)


def triangulate_constrained(xy: np.ndarray, edges: np.ndarray) -> Tuple[Triangulation, np.ndarray]:
    """``(triangulation, added (a, 2))``: the constrained Delaunay triangulation (PythonCDT) of
    ``xy (n, 2)`` (distinct points) in which each edge of ``edges (e, 2)`` is a chain of
    triangle edges. ``added``: points the engine made where constrained edges cross or run
    through a point; the triangles index ``xy`` followed by them."""
    centre = centre_of(xy)
    triangles, neighbours, vertices = engines.constrained_delaunay(xy - centre, np.asarray(edges, dtype=np.int64))
    everything = vertices + centre
    everything[:xy.shape[0]] = xy
    triangulation = _without_flat(everything, triangles, neighbours, "pythoncdt")
    return triangulation, everything[xy.shape[0]:]
