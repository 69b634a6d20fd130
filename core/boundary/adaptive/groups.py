"""Graph helpers over a triangulation's neighbour table ``neighbours (m, 3)`` (the triangle
across the edge opposite each corner, -1 on the outside): edge-connected groups of flagged
triangles, and the triangles next to them."""

from __future__ import annotations

from typing import Tuple

import numpy as np

from ...rows import row_any


def groups(flags: np.ndarray, neighbours: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """``(members, label)``: the flagged triangles and the edge-connected group of each."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    members = np.flatnonzero(flags)
    index = np.full(flags.size, -1)
    index[members] = np.arange(members.size)
    across = neighbours[members]
    linked = (across >= 0) & flags[np.where(across >= 0, across, 0)]
    rows = np.repeat(np.arange(members.size), 3)[linked.ravel()]
    cols = index[across.ravel()[linked.ravel()]]
    graph = coo_matrix((np.ones(rows.size), (rows, cols)), shape=(members.size, members.size))
    return members, connected_components(graph, directed=False)[1]


def in_groups(flags: np.ndarray, neighbours: np.ndarray, least: int) -> np.ndarray:
    """``flags`` restricted to edge-connected groups of at least ``least`` triangles."""
    members, label = groups(flags, neighbours)
    out = np.zeros_like(flags)
    if members.size:
        out[members[np.bincount(label)[label] >= least]] = True
    return out


def touching(flags: np.ndarray, neighbours: np.ndarray, removed: np.ndarray) -> np.ndarray:
    """``flags`` restricted to the edge-connected groups with a triangle next to a ``removed``
    one or on the hull."""
    members, label = groups(flags, neighbours)
    out = np.zeros_like(flags)
    if members.size:
        across = neighbours[members]
        beside = row_any((across < 0) | removed[np.where(across >= 0, across, 0)])
        touched = np.zeros(label.max() + 1, dtype=bool)
        touched[label[beside]] = True
        out[members[touched[label]]] = True
    return out


def reached(neighbours: np.ndarray, flags: np.ndarray) -> np.ndarray:
    """``(m,) bool``: the triangles across an edge of a flagged one."""
    across_edges = neighbours[flags].ravel()
    out = np.zeros_like(flags)
    out[across_edges[across_edges >= 0]] = True
    return out


def facing(neighbours: np.ndarray, rows: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """``(facing (r, 3), inside (r, 3) bool)``: the triangles across each edge of ``rows``, 0
    where the edge is on the outside (``inside`` False), so they index arrays directly."""
    across = neighbours[rows]
    inside = across >= 0
    return np.where(inside, across, 0), inside


def group_nodes(label: np.ndarray, corners: np.ndarray, n: int) -> Tuple[np.ndarray, np.ndarray]:
    """``(group, node)``, each ``(p,)``: every pair of a group ``label (r,)`` and a node of its
    triangles ``corners (r, 3)`` (of ``n`` nodes) once, sorted by group."""
    pair = np.unique(np.repeat(label.astype(np.int64), 3) * n + corners.ravel())
    return pair // n, pair % n
