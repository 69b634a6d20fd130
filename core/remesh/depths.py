"""Depths of the nodes of a model-ready mesh, from every sounding.

Where the mesh is finer than the data, a node's depth is the linear interpolation in the
soundings' triangulation (the TIN of the nodes-as-soundings mesh); where it is coarser, it is
the mean of the soundings round the node, within half an element, so that a dense survey is not
aliased by picking one sounding per element (with fewer than three soundings that near, the TIN
again).
"""

from __future__ import annotations

from typing import Tuple

import numpy as np
from scipy.spatial import cKDTree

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
        self._order = np.argsort(corners, kind="stable")  # the triangles round each vertex
        self._starts = np.searchsorted(corners[self._order], np.arange(xy.shape[0] + 1))
        self.tree = cKDTree(xy)

    def _triangles_round(self, vertex: np.ndarray, owner_of: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """``(owner (c,), triangle (c,))``: every triangle round each of ``vertex (k,)``, with the
        ``owner_of (k,)`` entry of the vertex it is round."""
        counts = self._starts[vertex + 1] - self._starts[vertex]
        owner = np.repeat(owner_of, counts)
        offset = np.arange(owner.size) - np.repeat(np.cumsum(counts) - counts, counts)  # 0.. per vertex
        return owner, self._order[np.repeat(self._starts[vertex], counts) + offset] // 3

    def locate(self, points: np.ndarray, searches: Tuple[int, ...] = (6, 32)) -> Tuple[np.ndarray, np.ndarray]:
        """``(element (q,), weights (q, 3))``: the triangle holding each of ``points (q, 2)``
        and its barycentric weights; element -1 outside. Looked for among the triangles round
        the nearest vertices: the first ``searches[0]`` of them, then, for the points not found
        yet, up to ``searches[1]`` (long triangles between survey tracks)."""
        xy, triangles = self.xy, self.triangles
        element = np.full(points.shape[0], -1, dtype=np.int64)
        weights = np.zeros((points.shape[0], 3))
        done = 0
        for k in searches:
            k = min(k, xy.shape[0])
            todo = np.flatnonzero(element < 0)
            if todo.size == 0 or k <= done:
                break
            _, nearest = self.tree.query(points[todo], k=k, workers=-1)
            nearest = nearest.reshape(todo.size, k)
            for rank in range(done, k):
                left = element[todo] < 0
                if not left.any():
                    break
                owner, candidate = self._triangles_round(nearest[left, rank], todo[left])
                w = _barycentric(xy, triangles[candidate], points[owner])
                inside = (w >= -1e-9).all(axis=1)  # on an edge, whatever the rounding
                found_owner, first = np.unique(owner[inside], return_index=True)
                element[found_owner] = candidate[inside][first]
                found = np.clip(w[inside][first], 0.0, None)
                weights[found_owner] = found / found.sum(axis=1, keepdims=True)
            done = k
        return element, weights

    def nearest_weights(self, points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """``(element (q,), weights (q, 3))``: for points outside the triangles (a chord of a
        resampled shore, rounding), the triangle round each point's nearest vertex that it is
        least outside of, and its barycentric weights clipped to that triangle."""
        _, vertex = self.tree.query(points, k=1, workers=-1)
        owner, candidate = self._triangles_round(vertex, np.arange(points.shape[0]))
        w = _barycentric(self.xy, self.triangles[candidate], points[owner])
        best = np.lexsort((-w.min(axis=1), owner))  # per point, its least-outside triangle first
        first = best[np.concatenate([[True], owner[best][1:] != owner[best][:-1]])]
        clipped = np.clip(w[first], 0.0, None)
        return candidate[first], clipped / clipped.sum(axis=1, keepdims=True)


def locate(xy: np.ndarray, triangles: np.ndarray, points: np.ndarray,
           searches: Tuple[int, ...] = (6, 32)) -> Tuple[np.ndarray, np.ndarray]:
    """:meth:`Locator.locate` of ``points (q, 2)`` in ``triangles (m, 3)`` over ``xy (n, 2)``."""
    return Locator(xy, triangles).locate(points, searches)


def _barycentric(xy: np.ndarray, triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    a, b, c = xy[triangles[:, 0]], xy[triangles[:, 1]], xy[triangles[:, 2]]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    w0 = ((b[:, 0] - points[:, 0]) * (c[:, 1] - points[:, 1]) - (b[:, 1] - points[:, 1]) * (c[:, 0] - points[:, 0])) / area
    w1 = ((c[:, 0] - points[:, 0]) * (a[:, 1] - points[:, 1]) - (c[:, 1] - points[:, 1]) * (a[:, 0] - points[:, 0])) / area
    return np.column_stack([w0, w1, 1.0 - w0 - w1])


def linear_depths(xyz: np.ndarray, triangles: np.ndarray, points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """``(depth (q,), used (u,))``: z of the soundings ``xyz (n, 3)`` interpolated linearly in
    ``triangles`` at ``points (q, 2)`` (outside them: on the nearest triangle, clipped), and the
    soundings that had a weight."""
    locator = Locator(xyz[:, :2], triangles)
    element, weights = locator.locate(points)
    outside = element < 0
    if outside.any():
        element[outside], weights[outside] = locator.nearest_weights(points[outside])
    corners = triangles[element]
    out = (weights * xyz[corners, 2]).sum(axis=1)
    return out, np.unique(corners[weights > 0])


def mean_depths(xyz: np.ndarray, points: np.ndarray, radius: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(depth (q,), enough (q,) bool, used (u,))``: the mean z of the soundings ``xyz (n, 3)``
    within ``radius (q,)`` of each point (at most MEAN_NEIGHBOURS, nearest first); ``enough``
    False where fewer than MEAN_AT_LEAST are that near (then the mean of those, or the nearest
    sounding); and the soundings averaged."""
    k = min(MEAN_NEIGHBOURS, xyz.shape[0])
    distance, near = cKDTree(xyz[:, :2]).query(points, k=k, workers=-1)
    distance, near = distance.reshape(points.shape[0], k), near.reshape(points.shape[0], k)
    within = distance <= radius[:, None]
    within[:, 0] = True
    count = within.sum(axis=1)
    values = np.where(within, xyz[near, 2], 0.0)
    return values.sum(axis=1) / count, count >= MEAN_AT_LEAST, np.unique(near[within])


def node_depths(xyz: np.ndarray, triangles: np.ndarray, points: np.ndarray, element_size: np.ndarray,
                data_spacing: np.ndarray, method: str = "auto") -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(depth (q,), averaged (q,) bool, used (u,))``: the depth of each new node at ``points
    (q, 2)`` of local ``element_size (q,)``, from the soundings ``xyz (n, 3)`` with their TIN
    ``triangles`` and local ``data_spacing (n,)``, and the soundings that fed the depths.
    ``method``: ``"linear"``, ``"mean"`` or ``"auto"`` (the mean where the element is COARSER
    times the data spacing or more, else linear)."""
    if method not in DEPTH_METHODS:
        raise ValueError(f"unknown depth method {method!r}; choose one of {', '.join(DEPTH_METHODS)}")
    if method == "mean":
        averaged = np.ones(points.shape[0], dtype=bool)
    elif method == "linear":
        averaged = np.zeros(points.shape[0], dtype=bool)
    else:
        _, nearest = cKDTree(xyz[:, :2]).query(points, k=1, workers=-1)
        averaged = element_size >= COARSER * np.asarray(data_spacing)[nearest]
    depth = np.empty(points.shape[0])
    used = [np.zeros(0, dtype=np.int64)]
    if (~averaged).any():
        depth[~averaged], fed = linear_depths(xyz, triangles, points[~averaged])
        used.append(fed)
    if averaged.any():
        depth[averaged], enough, fed = mean_depths(xyz, points[averaged], 0.5 * element_size[averaged])
        used.append(fed)
        few = np.flatnonzero(averaged)[~enough]  # too few soundings round it to average: interpolate
        if few.size:
            depth[few], fed = linear_depths(xyz, triangles, points[few])
            averaged[few] = False
            used.append(fed)
    return depth, averaged, np.unique(np.concatenate(used))
