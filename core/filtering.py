"""Step 5 of CHETN-VI-47: delete the elements that lie outside the boundary.

Two rules, as the paper gives them:

* ``"boundary-nodes"`` (the paper's rule): delete every element whose three nodes are all boundary
  nodes. It removes most webbing across bays but also drops nodes whose every element has three
  boundary nodes, and keeps webbing where a pinched inlet leaves an interior node.
* ``"centroid"`` (the paper's proposed fix): keep an element when its centroid lies inside the
  boundary polygon, delete it otherwise.
"""

from __future__ import annotations

import numpy as np
import shapely

from .rows import row_all

FILTERS = ("centroid", "boundary-nodes")


def filter_elements(xy: np.ndarray, triangles: np.ndarray, *, rule: str,
                    boundary_polygon=None, boundary_mask: np.ndarray = None) -> np.ndarray:
    """``(m,) bool``: which of ``triangles (m, 3)`` over ``xy (n, 2)`` to keep.

    ``boundary_polygon`` (shapely, same coordinates as ``xy``) is needed by ``"centroid"``;
    ``boundary_mask (n,) bool`` (True for boundary nodes) by ``"boundary-nodes"``.
    """
    if rule == "boundary-nodes":
        if boundary_mask is None:
            raise ValueError("the boundary-nodes filter needs the boundary nodes")
        return ~row_all(boundary_mask[triangles])
    if rule == "centroid":
        if boundary_polygon is None:
            raise ValueError("the centroid filter needs the boundary polygon")
        centroids = (xy[triangles[:, 0]] + xy[triangles[:, 1]] + xy[triangles[:, 2]]) / 3.0  # mean(axis=1), faster
        shapely.prepare(boundary_polygon)
        return shapely.contains_xy(boundary_polygon, centroids[:, 0], centroids[:, 1])
    raise ValueError(f"unknown filter {rule!r}; choose one of {', '.join(FILTERS)}")
