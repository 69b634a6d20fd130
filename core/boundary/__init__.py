"""Boundary detection: the polygon round a scatter set, with its vertices at nodes.

``detect_boundary(xy, method)`` dispatches to a method; every method returns a :class:`Boundary`
whose rings are node indices, exterior rings clockwise (the paper's order) and hole rings
counter-clockwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
import shapely
from scipy.spatial import cKDTree

from ..progress import Progress, as_progress
from ..topology import ring_area as signed_area
from .adaptive import carve, triangle_neighbours
from .chetn import chetn_boundary

BOUNDARY_METHODS = ("chetn", "adaptive")


@dataclass(frozen=True)
class Boundary:
    """``rings``: tuple of ``(k,) int64`` node-index arrays; ``polygon``: the shapely
    Polygon or MultiPolygon they bound (coordinates as given, not shifted). ``kept``: for a
    method that carves a triangulation, ``(m,) bool`` over its triangles (the water), else None."""

    rings: tuple
    polygon: object
    kept: Optional[np.ndarray] = None

    @property
    def nodes(self) -> np.ndarray:
        """``(b,) int64``: every node on a ring, ascending."""
        return np.unique(np.concatenate(self.rings)) if self.rings else np.zeros(0, np.int64)

    def node_mask(self, n: int) -> np.ndarray:
        """``(n,) bool``: True for boundary nodes."""
        mask = np.zeros(n, dtype=bool)
        mask[self.nodes] = True
        return mask


def boundary_from_rings(xy: np.ndarray, rings: Sequence[np.ndarray]) -> Boundary:
    """Build a :class:`Boundary` from clockwise exterior rings and counter-clockwise holes.

    Each hole goes to the smallest exterior ring that contains it (a lake on an island sits in
    the island's hole of the outer water, and its own islands belong to the lake).
    """
    rings = [np.asarray(r, dtype=np.int64) for r in rings]
    areas = np.array([signed_area(xy, r) for r in rings])
    exteriors = [i for i, a in enumerate(areas) if a < 0]
    holes = [i for i, a in enumerate(areas) if a >= 0]
    shells = np.array([shapely.Polygon(xy[rings[i]]) for i in exteriors], dtype=object)
    inner_of = {k: [] for k in range(len(exteriors))}
    if holes:
        probes = shapely.points(np.array([_inner_point(xy, rings[i]) for i in holes]))
        # The shells are the query side, which shapely prepares: a large shell is tested once
        # against all the holes near it.
        shell_index, hole_index = shapely.STRtree(probes).query(shells, predicate="contains")
        owner = {}
        # Largest shell first, so that the smallest one containing the hole is written last.
        for h, k in sorted(zip(hole_index.tolist(), shell_index.tolist()), key=lambda p: (p[0], areas[exteriors[p[1]]])):
            owner[h] = k
        for h, k in sorted(owner.items()):
            inner_of[k].append(xy[rings[holes[h]]])
    polygons = [shapely.Polygon(xy[rings[i]], inner_of[k]) for k, i in enumerate(exteriors)]
    polygon = polygons[0] if len(polygons) == 1 else shapely.MultiPolygon(polygons)
    return Boundary(rings=tuple(rings), polygon=polygon)


def _inner_point(xy: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """A point just inside a hole ring: the midpoint of its first edge, nudged into the hole."""
    a, b = xy[ring[0]], xy[ring[1]]
    middle = 0.5 * (a + b)
    normal = np.array([-(b - a)[1], (b - a)[0]])  # left of a->b: inside a counter-clockwise ring
    return middle + 1e-6 * normal


def detect_boundary(xy: np.ndarray, method: str = "chetn", progress: Optional[Progress] = None,
                    tree: Optional[cKDTree] = None, triangles: Optional[np.ndarray] = None,
                    tightness: float = 1.0, neighbours: Optional[np.ndarray] = None,
                    polygon_xy: Optional[np.ndarray] = None) -> Boundary:
    """The boundary of ``xy (n, 2)`` (distinct, finite points) by ``method``.

    ``"chetn"``: the paper's tracing (one ring). ``"adaptive"``: carved from the Delaunay
    ``triangles (m, 3)`` (with their ``neighbours``; both computed when not given), with islands
    and separate water bodies; ``tightness`` is its one knob. The polygon is built on
    ``polygon_xy`` (default ``xy``): the same points in other coordinates, such as unshifted.
    """
    progress = as_progress(progress)
    if method not in BOUNDARY_METHODS:
        raise ValueError(
            f"unknown boundary method {method!r}; choose one of {', '.join(BOUNDARY_METHODS)}"
        )
    polygon_xy = xy if polygon_xy is None else polygon_xy
    if method == "chetn":
        ring = chetn_boundary(xy, progress, tree)
        return boundary_from_rings(polygon_xy, [ring])
    if triangles is None:
        from ..triangulate import triangulate

        triangulation = triangulate(xy)
        triangles, neighbours = triangulation.triangles, triangulation.neighbours
    if neighbours is None:
        neighbours = triangle_neighbours(triangles)
    kept = carve(xy, triangles, tightness=tightness, progress=progress, neighbours=neighbours)
    from ..topology import boundary_edges_of, boundary_rings

    rings = boundary_rings(xy, triangles[kept], boundary_edges_of(triangles, neighbours, kept))
    boundary = boundary_from_rings(polygon_xy, rings)
    return Boundary(rings=boundary.rings, polygon=boundary.polygon, kept=kept)
