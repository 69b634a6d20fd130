"""Smoothing of a quality mesh towards its size function: a few rounds of optimal Delaunay
triangulation (ODT) node moves on the mesh as Gmsh made it (same elements, boundary and
embedded-line nodes fixed).

Gmsh's Frontal-Delaunay elements scatter round the size asked by about 15% either way, so where
the size function grows at the grading asked, neighbouring elements differ by more than it. An
ODT move puts each free node at the mean of its elements' circumcentres weighted by area over
h^4 (the density of the size h in 2D): elements then follow the size function more closely,
and their shape stays as good. A move that would fold an element or make one thinner than both
MIN_ANGLE and what it was is taken back.
"""

from __future__ import annotations

from typing import Tuple

import numpy as np

from ..mesh import areas_and_min_angles
from ..topology import Corners, stable_order

ROUNDS = 3  # measured: most of the gain comes in the first round, none after the third
MIN_ANGLE = 30.0  # degrees: a move may not make an element thinner than this (or than it was)


def circumcentres(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """``(centres (m, 2), radii (m,))`` of the triangles with corners ``a, b, c (m, 2)``; a
    degenerate triangle's centre is ``a`` and its radius 0."""
    bx, by, cx, cy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1], c[:, 0] - a[:, 0], c[:, 1] - a[:, 1]
    d = 2.0 * (bx * cy - by * cx)
    with np.errstate(divide="ignore", invalid="ignore"):
        ux = (cy * (bx * bx + by * by) - by * (cx * cx + cy * cy)) / d
        uy = (bx * (cx * cx + cy * cy) - cx * (bx * bx + by * by)) / d
    finite = np.isfinite(ux) & np.isfinite(uy)
    ux, uy = np.where(finite, ux, 0.0), np.where(finite, uy, 0.0)
    return np.column_stack([ux, uy]) + a, np.where(finite, np.hypot(ux, uy), 0.0)


def _scattered(triangles: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """``(n,)``: the sum of the per-triangle ``values (m,)`` over each node's triangles."""
    return np.bincount(triangles.ravel(), weights=np.repeat(values, 3), minlength=n)


def odt_smoothed(xy: np.ndarray, triangles: np.ndarray, node_sizes: np.ndarray, fixed: np.ndarray,
                 rounds: int = ROUNDS) -> np.ndarray:
    """``(n, 2)``: the nodes ``xy (n, 2)`` of the counter-clockwise ``triangles (m, 3)`` after
    ``rounds`` ODT moves towards the element size ``node_sizes (n,)`` (linear in each element);
    the nodes flagged in ``fixed (n,)`` stay where they are."""
    n = xy.shape[0]
    origin = xy.mean(axis=0)
    current = xy - origin
    h = node_sizes[triangles].mean(axis=1)
    density = 1.0 / np.maximum(h, 1e-12) ** 4
    free = ~fixed & (np.bincount(triangles.ravel(), minlength=n) > 0)
    area, angle = areas_and_min_angles(current, triangles)
    movable = _may_move(triangles, n, free, area, angle, h, rounds)
    local = np.flatnonzero(movable[triangles].any(axis=1))
    if local.size < 0.5 * triangles.shape[0]:  # a lattice's inside: smooth only what can move
        nodes = np.unique(triangles[local])
        index = np.full(n, -1, dtype=np.int64)
        index[nodes] = np.arange(nodes.size)
        current[nodes] = _odt_rounds(current[nodes], index[triangles[local]], density[local], movable[nodes],
                                     area[local], angle[local], rounds)
    else:
        current = _odt_rounds(current, triangles, density, free, area, angle, rounds)
    return current + origin


def _may_move(triangles: np.ndarray, n: int, free: np.ndarray, area: np.ndarray, angle: np.ndarray,
              h: np.ndarray, rounds: int) -> np.ndarray:
    """``(n,) bool``: the free nodes that ``rounds`` ODT moves can move. A node in a regular
    hexagon of equilateral elements of one size is its own target; it moves only once a node
    of its elements has (one more ring of nodes each round)."""
    corners = Corners(triangles, n)
    count = np.diff(corners.starts)

    def spread(values: np.ndarray) -> np.ndarray:  # per node, max - min of its elements' values
        return corners.per_node(values, np.maximum, 0.0) - corners.per_node(values, np.minimum, 0.0)

    regular = np.zeros(n, dtype=bool)
    regular[corners.present] = True
    regular[triangles[angle < 60.0 - 1e-6].ravel()] = False
    regular &= (count == 6) & (spread(np.abs(area)) <= 1e-9 * np.abs(area).max()) & (spread(h) <= 1e-12 * h.max())
    moving = free & ~regular
    for _ in range(rounds - 1):  # a node next to one that moved may move in the next round
        moving = free & (moving | _next_to(triangles, moving))
    return moving


def _next_to(triangles: np.ndarray, flagged: np.ndarray) -> np.ndarray:
    """``(n,) bool``: the nodes sharing an element with a ``flagged`` one."""
    out = np.zeros(flagged.size, dtype=bool)
    out[triangles[flagged[triangles].any(axis=1)].ravel()] = True
    return out


def _odt_rounds(current: np.ndarray, triangles: np.ndarray, density: np.ndarray, free: np.ndarray,
                area: np.ndarray, angle: np.ndarray, rounds: int) -> np.ndarray:
    """``(n, 2)``: :func:`odt_smoothed`'s rounds on centred nodes ``current (n, 2)``, with each
    element's ``density (m,)``, ``area`` and smallest ``angle (m,)`` as they are."""
    n = current.shape[0]
    round_node = _incidence(triangles, n)
    for _ in range(rounds):
        corners = current[triangles]
        weight = np.abs(area) * density
        centres, _ = circumcentres(corners[:, 0], corners[:, 1], corners[:, 2])
        total = _scattered(triangles, weight, n)
        target = np.column_stack([_scattered(triangles, weight * centres[:, 0], n),
                                  _scattered(triangles, weight * centres[:, 1], n)])
        moving = free & (total > 0)
        proposed = current.copy()
        proposed[moving] = target[moving] / total[moving, None]
        floor = np.minimum(angle, MIN_ANGLE) - 1e-9
        area, angle = areas_and_min_angles(proposed, triangles)  # kept up to date: the next round's
        checked = np.arange(triangles.shape[0])
        while True:  # take back the moves round any element they spoil, until none is
            # Only the elements round the nodes taken back can change: the others were checked.
            subset = triangles[checked]
            spoiled = (area[checked] <= 0) | (angle[checked] < floor[checked])
            back = np.unique(subset[spoiled])
            back = back[(proposed[back] != current[back]).any(axis=1)]
            if back.size == 0:
                break
            proposed[back] = current[back]
            checked = round_node(back)
            area[checked], angle[checked] = areas_and_min_angles(proposed, triangles[checked])
        current = proposed
    return current


def _incidence(triangles: np.ndarray, n: int):
    """``round_node(nodes (k,)) -> (t,)``: the distinct triangles that have a corner in ``nodes``."""
    corners = triangles.ravel()
    order = stable_order(corners, n)
    starts = np.searchsorted(corners[order], np.arange(n + 1))

    def round_node(nodes: np.ndarray) -> np.ndarray:
        counts = starts[nodes + 1] - starts[nodes]
        offset = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
        return np.unique(order[np.repeat(starts[nodes], counts) + offset] // 3)

    return round_node


__all__ = ["circumcentres", "odt_smoothed"]
