"""Step 4 of CHETN-VI-47: Delaunay triangulation of the nodes (scipy's Qhull)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import Delaunay, QhullError

from .topology import signed_areas


@dataclass(frozen=True)
class Triangulation:
    """``triangles (m, 3) int64``: counter-clockwise, indices into the points given, none of zero
    area. ``neighbours (m, 3) int64``: the triangle across the edge opposite each corner, -1 on
    the outside. ``left_out (c,) int64``: points Qhull did not use as a vertex (coincident to
    within rounding). ``degenerate (z,) int64``: points whose only triangles had zero area."""

    triangles: np.ndarray
    left_out: np.ndarray
    degenerate: np.ndarray
    neighbours: np.ndarray = None


def centre_of(xy: np.ndarray) -> np.ndarray:
    """``(2,)``: the centre of the bounding box, to shift by before any geometry."""
    return 0.5 * (xy.min(axis=0) + xy.max(axis=0))


def triangulate(xy: np.ndarray) -> Triangulation:
    """Delaunay triangulation of ``xy (n, 2)`` (distinct points, not all on one line), in a
    canonical order of the points, so the same point set always gives the same triangles.

    Coordinates are shifted to their centre first: projected coordinates are ~1e6 m, and Qhull
    loses digits on large offsets.
    """
    # Qhull's answer for co-circular points (grids) depends on the input order: triangulate the
    # points in lexicographic order so that the mesh depends on the point set alone.
    order = np.lexsort((xy[:, 1], xy[:, 0]))
    local = (xy - centre_of(xy))[order]
    try:
        delaunay = Delaunay(local)
    except QhullError as error:
        raise ValueError(
            "the triangulation failed: the nodes are (nearly) all on one line or coincide "
            f"({str(error).splitlines()[0] if str(error) else 'Qhull error'}); check the coordinates"
        ) from None
    triangles = np.array(delaunay.simplices, dtype=np.int64)
    neighbours = np.array(delaunay.neighbors, dtype=np.int64)
    clockwise = signed_areas(local, triangles) < 0
    # Swap corners 1 and 2 of clockwise triangles, and the neighbours opposite them with them.
    triangles[clockwise, 1], triangles[clockwise, 2] = triangles[clockwise, 2], triangles[clockwise, 1].copy()
    neighbours[clockwise, 1], neighbours[clockwise, 2] = neighbours[clockwise, 2], neighbours[clockwise, 1].copy()
    areas = signed_areas(local, triangles)
    triangles = order[triangles]
    # Zero area relative to the local scale: Qhull can return flat triangles on collinear nodes.
    extent = float(np.ptp(local, axis=0).max())
    flat = areas <= 1e-14 * extent * extent
    used = np.zeros(xy.shape[0], dtype=bool)
    used[triangles.ravel()] = True
    kept = triangles[~flat]
    renumber = np.full(triangles.shape[0] + 1, -1, dtype=np.int64)  # last slot: Qhull's -1
    renumber[np.flatnonzero(~flat)] = np.arange(kept.shape[0])
    kept_neighbours = renumber[neighbours[~flat]]
    still_used = np.zeros(xy.shape[0], dtype=bool)
    still_used[kept.ravel()] = True
    left_out = np.flatnonzero(~used)
    degenerate = np.flatnonzero(used & ~still_used)
    return Triangulation(triangles=kept, left_out=left_out, degenerate=degenerate, neighbours=kept_neighbours)
