"""What every rule of the adaptive boundary reads, built once per carving."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np
from scipy.spatial import cKDTree

from ...rows import row_any, row_max
from ...spacing import SPACING, NodeSpacing, SpacingThresholds, TriangleShapes, node_spacing, triangle_shapes
from ...topology import Corners, spatial_order, triangle_neighbours


@dataclass(frozen=True)
class CarveContext:
    """A Delaunay triangulation ``triangles (m, 3)`` of the nodes ``xy (n, 2)`` (centred) with
    its ``neighbours (m, 3)``, ``corners`` grouped by node, triangle ``shapes``, the nodes'
    ``spacing`` (rule 1), ``coarsest (m,)``: the spacing of each triangle's coarsest corner, which
    size is judged against (so that an abrupt change of spacing, a fine channel survey in a
    coarse model, does not look like land), ``on_hull (m,) bool`` and ``rank (n,)``: each node's
    place in the canonical spatial order, which breaks ties so that the result does not depend
    on how the nodes are numbered."""

    xy: np.ndarray
    triangles: np.ndarray
    neighbours: np.ndarray
    corners: Corners
    shapes: TriangleShapes
    spacing: NodeSpacing
    coarsest: np.ndarray
    on_hull: np.ndarray
    rank: np.ndarray

    @property
    def n(self) -> int:
        return self.xy.shape[0]

    @functools.cached_property
    def tree(self) -> cKDTree:
        """A KD-tree of the nodes, built on first use (the islands' and the repair's searches)."""
        return cKDTree(self.xy, balanced_tree=False, compact_nodes=False)  # built twice as fast


def carve_context(xy: np.ndarray, triangles: np.ndarray, neighbours: Optional[np.ndarray] = None,
                  nearest: Optional[Tuple[np.ndarray, np.ndarray]] = None,
                  thresholds: SpacingThresholds = SPACING) -> CarveContext:
    """The :class:`CarveContext` of ``triangles`` over ``xy``. ``nearest``: the nodes' nearest
    nodes (:func:`...spacing.nearest_nodes`), given when ``xy`` is in the canonical spatial
    order (the pipeline's), else found here."""
    n = xy.shape[0]
    if neighbours is None:
        neighbours = triangle_neighbours(triangles)
    corners = Corners(triangles, n)
    shapes = triangle_shapes(xy, triangles)
    spacing = node_spacing(xy, triangles, shapes, corners, nearest, thresholds)
    rank = np.empty(n, dtype=np.int64)
    rank[np.arange(n) if nearest is not None else spatial_order(xy)] = np.arange(n)
    return CarveContext(xy=xy, triangles=triangles, neighbours=neighbours, corners=corners, shapes=shapes,
                        spacing=spacing, coarsest=row_max(spacing.spacing[triangles]),
                        on_hull=row_any(neighbours < 0), rank=rank)
