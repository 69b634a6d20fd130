"""Depths of the nodes of a model-ready mesh, from every sounding.

Where the mesh is finer than the data, a node's depth is the linear interpolation in the
soundings' triangulation (the TIN of the nodes-as-soundings mesh); where it is coarser, it is
the mean of the soundings round the node, within half an element, so that a dense survey is not
aliased by picking one sounding per element (with fewer than three soundings that near, the TIN
again).
"""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np
from scipy.spatial import cKDTree

from ..topology import CHUNK, stable_order

DEPTH_METHODS = ("auto", "linear", "mean")
COARSER = 2.0  # an element this many times the local sounding spacing averages the soundings
MEAN_NEIGHBOURS = 64  # soundings averaged at most round a node
MEAN_AT_LEAST = 3  # fewer soundings than this round a node: interpolate on the TIN instead


class Locator:
    """Finds the triangle of ``triangles (m, 3)`` over ``xy (n, 2)`` that holds a point; built
    once, asked many times."""

    def __init__(self, xy: np.ndarray, triangles: np.ndarray) -> None:
        self.xy, self.triangles = xy, triangles
        corners = triangles.ravel()
        self._order = stable_order(corners, xy.shape[0])  # the triangles round each vertex
        self._starts = np.searchsorted(corners[self._order], np.arange(xy.shape[0] + 1))
        self.tree = cKDTree(xy)
        # Each triangle's first corner and the inverse of its edge matrix [b - a, c - a]: a
        # point's weights are then one small product, gathered per candidate from one row.
        a, b, c = xy[triangles[:, 0]], xy[triangles[:, 1]], xy[triangles[:, 2]]
        e1, e2 = b - a, c - a
        det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            self._frames = np.column_stack([a, e2[:, 1] / det, -e2[:, 0] / det, -e1[:, 1] / det, e1[:, 0] / det])

    def _triangles_round(self, vertex: np.ndarray, owner_of: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """``(owner (c,), triangle (c,))``: every triangle round each of ``vertex (k,)``, with the
        ``owner_of (k,)`` entry of the vertex it is round (in the order of ``vertex``)."""
        counts = self._starts[vertex + 1] - self._starts[vertex]
        owner = np.repeat(owner_of, counts)
        offset = np.arange(owner.size) - np.repeat(np.cumsum(counts) - counts, counts)  # 0.. per vertex
        return owner, self._order[np.repeat(self._starts[vertex], counts) + offset] // 3

    def weights(self, element: np.ndarray, points: np.ndarray) -> np.ndarray:
        """``(q, 3)``: the barycentric weights of ``points (q, 2)`` in the triangles ``element (q,)``
        (NaN in a degenerate one)."""
        frame = self._frames[element]
        d = points - frame[:, :2]
        out = np.empty((element.size, 3))
        out[:, 1] = frame[:, 2] * d[:, 0] + frame[:, 3] * d[:, 1]
        out[:, 2] = frame[:, 4] * d[:, 0] + frame[:, 5] * d[:, 1]
        out[:, 0] = 1.0 - out[:, 1] - out[:, 2]
        return out

    def locate(self, points: np.ndarray, searches: Tuple[int, ...] = (1, 6, 32),
               nearest_vertex: Optional[np.ndarray] = None) -> Tuple[np.ndarray, np.ndarray]:
        """``(element (q,), weights (q, 3))``: the triangle holding each of ``points (q, 2)``
        and its barycentric weights; element -1 outside. Looked for among the triangles round
        the nearest vertex (``nearest_vertex (q,)`` where known), then, for the points not found
        yet, round the next ones up to ``searches[1]``, then ``searches[2]`` (long triangles
        between survey tracks)."""
        element = np.full(points.shape[0], -1, dtype=np.int64)
        weights = np.zeros((points.shape[0], 3))
        # By blocks: a million points' candidates are hundreds of MB of temporaries.
        for start in range(0, points.shape[0], CHUNK):
            part = slice(start, start + CHUNK)
            element[part], weights[part] = self._locate(
                points[part], searches, None if nearest_vertex is None else nearest_vertex[part])
        return element, weights

    def _locate(self, points: np.ndarray, searches: Tuple[int, ...],
                nearest_vertex: Optional[np.ndarray]) -> Tuple[np.ndarray, np.ndarray]:
        """:meth:`locate` of one chunk of points."""
        element = np.full(points.shape[0], -1, dtype=np.int64)
        weights = np.zeros((points.shape[0], 3))
        done = 0
        for k in searches:
            k = min(k, self.xy.shape[0])
            todo = np.flatnonzero(element < 0)
            if todo.size == 0 or k <= done:
                break
            if k == 1 and nearest_vertex is not None:
                nearest = nearest_vertex.reshape(-1, 1)
            else:
                nearest = self.tree.query(points[todo], k=k, workers=-1)[1].reshape(todo.size, k)
            for rank in range(done, k):
                left = element[todo] < 0
                if not left.any():
                    break
                owner, candidate = self._triangles_round(nearest[left, rank], todo[left])
                w = self.weights(candidate, points[owner])
                inside = np.flatnonzero((w >= -1e-9).all(axis=1))  # on an edge, whatever the rounding
                # Owners come in increasing order: the first candidate inside per owner wins.
                first = inside[np.concatenate([[True], owner[inside][1:] != owner[inside][:-1]])] if inside.size else inside
                found_owner = owner[first]
                element[found_owner] = candidate[first]
                found = np.clip(w[first], 0.0, None)
                weights[found_owner] = found / found.sum(axis=1, keepdims=True)
            done = k
        return element, weights

    def nearest_weights(self, points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """``(element (q,), weights (q, 3))``: for points outside the triangles (a chord of a
        resampled shore, rounding), the triangle round each point's nearest vertex that it is
        least outside of, and its barycentric weights clipped to that triangle."""
        _, vertex = self.tree.query(points, k=1, workers=-1)
        owner, candidate = self._triangles_round(vertex, np.arange(points.shape[0]))
        w = np.nan_to_num(self.weights(candidate, points[owner]), nan=-np.inf)
        best = np.lexsort((-w.min(axis=1), owner))  # per point, its least-outside triangle first
        first = best[np.concatenate([[True], owner[best][1:] != owner[best][:-1]])]
        clipped = np.clip(w[first], 0.0, None)
        return candidate[first], clipped / clipped.sum(axis=1, keepdims=True)


def locate(xy: np.ndarray, triangles: np.ndarray, points: np.ndarray,
           searches: Tuple[int, ...] = (1, 6, 32)) -> Tuple[np.ndarray, np.ndarray]:
    """:meth:`Locator.locate` of ``points (q, 2)`` in ``triangles (m, 3)`` over ``xy (n, 2)``."""
    return Locator(xy, triangles).locate(points, searches)


def linear_depths(xyz: np.ndarray, triangles: np.ndarray, points: np.ndarray, *, locator: Optional[Locator] = None,
                  located: Optional[Tuple[np.ndarray, np.ndarray]] = None) -> Tuple[np.ndarray, np.ndarray]:
    """``(depth (q,), used (u,))``: z of the soundings ``xyz (n, 3)`` interpolated linearly in
    ``triangles`` at ``points (q, 2)`` (outside them: on the nearest triangle, clipped), and the
    soundings that had a weight. ``locator``: the :class:`Locator` of ``xyz`` and ``triangles``
    where one is at hand; ``located``: ``points``' :meth:`Locator.locate` where already known."""
    locator = locator or Locator(xyz[:, :2], triangles)
    element, weights = located if located is not None else locator.locate(points)
    element, weights = element.copy(), weights.copy()
    outside = element < 0
    if outside.any():
        element[outside], weights[outside] = locator.nearest_weights(points[outside])
    corners = triangles[element]
    out = (weights * xyz[corners, 2]).sum(axis=1)
    return out, np.unique(corners[weights > 0])


def mean_depths(xyz: np.ndarray, points: np.ndarray, radius: np.ndarray,
                tree: Optional[cKDTree] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(depth (q,), enough (q,) bool, used (u,))``: the mean z of the soundings ``xyz (n, 3)``
    within ``radius (q,)`` of each point (at most MEAN_NEIGHBOURS, nearest first); ``enough``
    False where fewer than MEAN_AT_LEAST are that near (then the mean of those, or the nearest
    sounding); and the soundings averaged. ``tree``: the soundings' cKDTree where one is at hand."""
    k = min(MEAN_NEIGHBOURS, xyz.shape[0])
    distance, near = (tree or cKDTree(xyz[:, :2])).query(points, k=k, workers=-1)
    distance, near = distance.reshape(points.shape[0], k), near.reshape(points.shape[0], k)
    within = distance <= radius[:, None]
    within[:, 0] = True
    count = within.sum(axis=1)
    values = np.where(within, xyz[near, 2], 0.0)
    return values.sum(axis=1) / count, count >= MEAN_AT_LEAST, np.unique(near[within])


def node_depths(xyz: np.ndarray, triangles: np.ndarray, points: np.ndarray, element_size: np.ndarray,
                data_spacing: np.ndarray, method: str = "auto", *, locator: Optional[Locator] = None,
                located: Optional[Tuple[np.ndarray, np.ndarray]] = None,
                nearest: Optional[np.ndarray] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(depth (q,), averaged (q,) bool, used (u,))``: the depth of each new node at ``points
    (q, 2)`` of local ``element_size (q,)``, from the soundings ``xyz (n, 3)`` with their TIN
    ``triangles`` and local ``data_spacing (n,)``, and the soundings that fed the depths.
    ``method``: ``"linear"``, ``"mean"`` or ``"auto"`` (the mean where the element is COARSER
    times the data spacing or more, else linear). ``locator`` and ``located`` as for
    :func:`linear_depths`; ``nearest (q,)``: each point's nearest sounding, where known."""
    if method not in DEPTH_METHODS:
        raise ValueError(f"unknown depth method {method!r}; choose one of {', '.join(DEPTH_METHODS)}")
    locator = locator or Locator(xyz[:, :2], triangles)
    if method == "mean":
        averaged = np.ones(points.shape[0], dtype=bool)
    elif method == "linear":
        averaged = np.zeros(points.shape[0], dtype=bool)
    else:
        if nearest is None:
            nearest = locator.tree.query(points, k=1, workers=-1)[1]
        averaged = element_size >= COARSER * np.asarray(data_spacing)[nearest]
    depth = np.empty(points.shape[0])
    used = [np.zeros(0, dtype=np.int64)]

    def linear(which: np.ndarray):
        known = None if located is None else (located[0][which], located[1][which])
        return linear_depths(xyz, triangles, points[which], locator=locator, located=known)

    if (~averaged).any():
        depth[~averaged], fed = linear(~averaged)
        used.append(fed)
    if averaged.any():
        depth[averaged], enough, fed = mean_depths(xyz, points[averaged], 0.5 * element_size[averaged], locator.tree)
        used.append(fed)
        few = np.flatnonzero(averaged)[~enough]  # too few soundings round it to average: interpolate
        if few.size:
            depth[few], fed = linear(few)
            averaged[few] = False
            used.append(fed)
    return depth, averaged, np.unique(np.concatenate(used))
