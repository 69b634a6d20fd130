"""Boundary detection: the polygon round a scatter set, with its vertices at nodes.

``detect_boundary(xy, method)`` dispatches to a method; every method returns a :class:`Boundary`
whose rings are node indices, exterior rings clockwise (the paper's order) and hole rings
counter-clockwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from ..progress import Progress, as_progress
from ..spacing import NodeSpacing
from ..topology import boundary_edges_of, boundary_rings, rings_polygon
from .adaptive import carve
from .chetn import chetn_boundary

BOUNDARY_METHODS = ("chetn", "adaptive")


@dataclass(frozen=True)
class Boundary:
    """``rings``: tuple of ``(k,) int64`` node-index arrays; ``polygon``: the shapely
    Polygon or MultiPolygon they bound (coordinates as given, not shifted). ``kept``: for a
    method that carves a triangulation, ``(m,) bool`` over its triangles (the water), else None.
    ``isolated``: nodes such a method left in no triangle, since each of theirs crossed land;
    ``spacing``: the :class:`..spacing.NodeSpacing` it judged the triangles by, where it did."""

    rings: tuple
    polygon: object
    kept: Optional[np.ndarray] = None
    isolated: Optional[np.ndarray] = None
    spacing: Optional[NodeSpacing] = None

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
    """A :class:`Boundary` from clockwise exterior rings and counter-clockwise holes over
    ``xy (n, 2 or 3)`` (z, where given, is kept on the polygon's vertices)."""
    rings = tuple(np.asarray(r, dtype=np.int64) for r in rings)
    return Boundary(rings=rings, polygon=rings_polygon(xy, rings))


def detect_boundary(xy: np.ndarray, method: str = "chetn", progress: Optional[Progress] = None, *,
                    triangulation=None, tightness: float = 1.0,
                    polygon_xyz: Optional[np.ndarray] = None, nearest=None) -> Boundary:
    """The boundary of ``xy (n, 2)`` (distinct, finite points) by ``method``.

    ``"chetn"``: the paper's tracing (one ring). ``"adaptive"``: carved from the Delaunay
    ``triangulation`` of ``xy`` (made here when not given), with islands and separate water
    bodies; ``tightness`` is its one knob; ``nearest``: the nearest nodes of ``xy`` in the
    canonical spatial order, where already found (see :func:`..spacing.nearest_nodes`). The
    polygon is built on ``polygon_xyz (n, 2 or 3)`` (default ``xy``): the same points in other
    coordinates, such as unshifted and with their z.
    """
    progress = as_progress(progress)
    if method not in BOUNDARY_METHODS:
        raise ValueError(
            f"unknown boundary method {method!r}; choose one of {', '.join(BOUNDARY_METHODS)}"
        )
    polygon_xyz = xy if polygon_xyz is None else polygon_xyz
    if method == "chetn":
        ring = chetn_boundary(xy, progress)
        return boundary_from_rings(polygon_xyz, [ring])
    if triangulation is None:
        from ..triangulate import triangulate

        triangulation = triangulate(xy)
    triangles, neighbours = triangulation.triangles, triangulation.neighbours
    carving = carve(xy, triangles, tightness=tightness, progress=progress, neighbours=neighbours, nearest=nearest)
    kept = carving.keep
    rings = boundary_rings(xy, triangles[kept], boundary_edges_of(triangles, neighbours, kept))
    boundary = boundary_from_rings(polygon_xyz, rings)
    return Boundary(rings=boundary.rings, polygon=boundary.polygon, kept=kept, isolated=carving.isolated,
                    spacing=carving.spacing)
