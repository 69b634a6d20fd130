"""Mesh topology: the boundary rings of a triangle mesh, from its edges."""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Dict, List

import numpy as np


def ring_area(xy: np.ndarray, ring: np.ndarray) -> float:
    """Shoelace area of ``ring (k,)`` over ``xy (n, 2)``: negative when it runs clockwise."""
    pts = xy[ring] - xy[ring].mean(axis=0)
    return 0.5 * float(np.dot(pts[:, 0], np.roll(pts[:, 1], -1)) - np.dot(np.roll(pts[:, 0], -1), pts[:, 1]))


def boundary_edges(triangles: np.ndarray) -> np.ndarray:
    """``(e, 2) int64``: directed edges of counter-clockwise ``triangles (m, 3)`` that belong to
    one triangle only; they run with the mesh on their left."""
    if triangles.shape[0] == 0:
        return np.zeros((0, 2), dtype=np.int64)
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]).astype(np.int64)
    undirected = np.sort(edges, axis=1)
    _, inverse, counts = np.unique(undirected, axis=0, return_inverse=True, return_counts=True)
    return edges[counts[inverse.ravel()] == 1]


def boundary_edges_of(triangles: np.ndarray, neighbours: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """``(e, 2)``: boundary edges of the kept ``triangles[keep]``, from the neighbour table of
    the whole triangulation (faster than matching edges): an edge is on the boundary when the
    triangle across it is missing or not kept. Directed with the kept mesh on the left."""
    kept = np.flatnonzero(keep)
    across = neighbours[kept]
    open_edge = (across < 0) | ~keep[np.where(across >= 0, across, 0)]
    rows, corner = np.nonzero(open_edge)
    t = triangles[kept[rows]]
    return np.column_stack([t[np.arange(rows.size), (corner + 1) % 3], t[np.arange(rows.size), (corner + 2) % 3]])


def boundary_rings(xy: np.ndarray, triangles: np.ndarray, edges: np.ndarray = None) -> List[np.ndarray]:
    """The closed boundary rings of a mesh: ``(k,) int64`` node indices each, exterior rings
    clockwise and hole rings counter-clockwise (the order the CHETN boundary uses), largest
    exterior first. A node where two parts of the mesh touch (a bow-tie) starts a new ring, so
    every ring is simple. ``edges``: the boundary edges, when already known."""
    edges = boundary_edges(triangles) if edges is None else edges
    outgoing: Dict[int, List[int]] = defaultdict(list)
    for a, b in edges.tolist():
        outgoing[a].append(b)
    used = set()
    rings: List[np.ndarray] = []
    for a, b in sorted(edges.tolist()):
        if (a, b) in used:
            continue
        ring = [a]
        u, v = a, b
        while True:
            used.add((u, v))
            if v == a:
                break
            ring.append(v)
            choices = [w for w in outgoing[v] if (v, w) not in used]
            if not choices:
                break
            if len(choices) == 1:
                w = choices[0]
            else:
                # At a pinch, follow the edge that bounds the same wedge of mesh: the first one met
                # turning clockwise from the edge we came in on.
                back = math.atan2(xy[u, 1] - xy[v, 1], xy[u, 0] - xy[v, 0])

                def clockwise_turn(w, v=v, back=back):
                    turn = (back - math.atan2(xy[w, 1] - xy[v, 1], xy[w, 0] - xy[v, 0])) % (2 * math.pi)
                    return turn or 2 * math.pi

                w = min(choices, key=clockwise_turn)
            u, v = v, w
        rings.append(np.asarray(ring, dtype=np.int64))
    # The mesh runs on the left of its boundary edges: exteriors counter-clockwise. Reverse all.
    rings = [r[::-1].copy() for r in rings]
    areas = [ring_area(xy, r) for r in rings]
    order = sorted(range(len(rings)), key=lambda i: (areas[i] >= 0, areas[i] if areas[i] < 0 else -areas[i]))
    return [rings[i] for i in order]
