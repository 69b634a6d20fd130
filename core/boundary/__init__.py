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
from .chetn import chetn_boundary

BOUNDARY_METHODS = ("chetn",)


@dataclass(frozen=True)
class Boundary:
    """``rings``: tuple of ``(k,) int64`` node-index arrays; ``polygon``: the shapely
    Polygon or MultiPolygon they bound (coordinates as given, not shifted)."""

    rings: tuple
    polygon: object

    @property
    def nodes(self) -> np.ndarray:
        """``(b,) int64``: every node on a ring, ascending."""
        return np.unique(np.concatenate(self.rings)) if self.rings else np.zeros(0, np.int64)

    def node_mask(self, n: int) -> np.ndarray:
        """``(n,) bool``: True for boundary nodes."""
        mask = np.zeros(n, dtype=bool)
        mask[self.nodes] = True
        return mask


def signed_area(xy: np.ndarray, ring: np.ndarray) -> float:
    """Shoelace area of ``ring`` over ``xy``: negative when the ring runs clockwise."""
    pts = xy[ring] - xy[ring].mean(axis=0)
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def boundary_from_rings(xy: np.ndarray, rings: Sequence[np.ndarray]) -> Boundary:
    """Build a :class:`Boundary` from clockwise exterior rings and counter-clockwise holes."""
    exteriors = [r for r in rings if signed_area(xy, r) < 0]
    holes = [r for r in rings if signed_area(xy, r) >= 0]
    polygons = []
    for exterior in exteriors:
        shell = shapely.Polygon(xy[exterior])
        inside = [h for h in holes if shell.contains(shapely.Point(xy[h[0]])) or shell.covers(shapely.Polygon(xy[h]))]
        polygons.append(shapely.Polygon(xy[exterior], [xy[h] for h in inside]))
    polygon = polygons[0] if len(polygons) == 1 else shapely.MultiPolygon(polygons)
    return Boundary(rings=tuple(np.asarray(r, dtype=np.int64) for r in rings), polygon=polygon)


def detect_boundary(xy: np.ndarray, method: str = "chetn", progress: Optional[Progress] = None,
                    tree: Optional[cKDTree] = None) -> Boundary:
    """The boundary of ``xy (n, 2)`` (distinct, finite points) by ``method``."""
    progress = as_progress(progress)
    if method not in BOUNDARY_METHODS:
        raise ValueError(
            f"unknown boundary method {method!r}; choose one of {', '.join(BOUNDARY_METHODS)}"
        )
    ring = chetn_boundary(xy, progress, tree)
    return boundary_from_rings(xy, [ring])
