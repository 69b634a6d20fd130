"""Small geometric helpers shared by the boundary methods: orientation, segment conflicts, and a
uniform grid of boundary edges that is updated as a boundary changes."""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Dict, Iterable, List, Set, Tuple

import numpy as np
from scipy.spatial import cKDTree

from ..topology import box_side


def orient(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    """Twice the signed area of triangle a, b, c: > 0 when c is left of a->b."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def _on_segment(ax, ay, bx, by, px, py) -> bool:
    """p, known to be collinear with a-b, lies within the closed segment a-b."""
    return min(ax, bx) <= px <= max(ax, bx) and min(ay, by) <= py <= max(ay, by)


def segments_touch(a: Tuple[float, float], b: Tuple[float, float],
                   c: Tuple[float, float], d: Tuple[float, float]) -> bool:
    """Closed segments a-b and c-d share at least one point."""
    o1 = orient(a[0], a[1], b[0], b[1], c[0], c[1])
    o2 = orient(a[0], a[1], b[0], b[1], d[0], d[1])
    o3 = orient(c[0], c[1], d[0], d[1], a[0], a[1])
    o4 = orient(c[0], c[1], d[0], d[1], b[0], b[1])
    if ((o1 > 0 and o2 < 0) or (o1 < 0 and o2 > 0)) and ((o3 > 0 and o4 < 0) or (o3 < 0 and o4 > 0)):
        return True
    return (
        (o1 == 0 and _on_segment(a[0], a[1], b[0], b[1], c[0], c[1]))
        or (o2 == 0 and _on_segment(a[0], a[1], b[0], b[1], d[0], d[1]))
        or (o3 == 0 and _on_segment(c[0], c[1], d[0], d[1], a[0], a[1]))
        or (o4 == 0 and _on_segment(c[0], c[1], d[0], d[1], b[0], b[1]))
    )


def overlap_at_shared_end(s: Tuple[float, float], p: Tuple[float, float],
                          q: Tuple[float, float]) -> bool:
    """Segments s-p and s-q, which share the end s, overlap beyond it (same direction, collinear)."""
    if orient(s[0], s[1], p[0], p[1], q[0], q[1]) != 0:
        return False
    return (p[0] - s[0]) * (q[0] - s[0]) + (p[1] - s[1]) * (q[1] - s[1]) > 0


class EdgeGrid:
    """Boundary edges bucketed in square cells, so that crossing tests stay local.

    An edge is keyed by its start node ``u`` (the boundary's successor map gives its end). It is
    registered in every cell its segment passes through (plus a one-cell margin across the
    segment, which absorbs rounding at cell borders).
    """

    def __init__(self, cell: float, origin: Tuple[float, float]) -> None:
        self.cell = float(cell)
        self.x0, self.y0 = float(origin[0]), float(origin[1])
        self.cells: Dict[Tuple[int, int], Set[int]] = defaultdict(set)

    def _cover(self, ax: float, ay: float, bx: float, by: float) -> Iterable[Tuple[int, int]]:
        h, x0, y0 = self.cell, self.x0, self.y0
        i0, i1 = sorted((math.floor((ax - x0) / h), math.floor((bx - x0) / h)))
        j0, j1 = sorted((math.floor((ay - y0) / h), math.floor((by - y0) / h)))
        if (i1 - i0 + 1) * (j1 - j0 + 1) <= 16:
            return [(i, j) for i in range(i0, i1 + 1) for j in range(j0, j1 + 1)]
        if i1 - i0 >= j1 - j0:
            return self._sweep(ax, ay, bx, by, x0, y0)
        return [(i, j) for j, i in self._sweep(ay, ax, by, bx, y0, x0)]

    def _sweep(self, ax: float, ay: float, bx: float, by: float, x0: float, y0: float) -> List[Tuple[int, int]]:
        """Cells column by column along x (the segment's longer extent), with the one-cell margin."""
        h = self.cell
        cells: List[Tuple[int, int]] = []
        for i in range(math.floor((min(ax, bx) - x0) / h), math.floor((max(ax, bx) - x0) / h) + 1):
            xl = max(min(ax, bx), x0 + i * h)
            xr = min(max(ax, bx), x0 + (i + 1) * h)
            ya = ay + (by - ay) * (xl - ax) / (bx - ax)
            yb = ay + (by - ay) * (xr - ax) / (bx - ax)
            jl, jr = sorted((math.floor((ya - y0) / h), math.floor((yb - y0) / h)))
            cells.extend((i, j) for j in range(jl - 1, jr + 2))
        return cells

    def add(self, u: int, a: Tuple[float, float], b: Tuple[float, float]) -> None:
        for key in self._cover(a[0], a[1], b[0], b[1]):
            self.cells[key].add(u)

    def remove(self, u: int, a: Tuple[float, float], b: Tuple[float, float]) -> None:
        for key in self._cover(a[0], a[1], b[0], b[1]):
            bucket = self.cells.get(key)
            if bucket is not None:
                bucket.discard(u)
                if not bucket:
                    del self.cells[key]

    def near(self, a: Tuple[float, float], b: Tuple[float, float]) -> Set[int]:
        """Start nodes of the edges that may touch segment a-b."""
        found: Set[int] = set()
        cells = self.cells
        for key in self._cover(a[0], a[1], b[0], b[1]):
            bucket = cells.get(key)
            if bucket:
                found |= bucket
        return found


def typical_spacing(xy: np.ndarray, tree: cKDTree, sample: int = 20000) -> float:
    """Median distance from a node to its nearest neighbour, from an evenly spaced sample."""
    step = max(1, xy.shape[0] // sample)
    distances, _ = tree.query(xy[::step], k=2)
    spacing = float(np.median(distances[:, 1]))
    if spacing > 0:
        return spacing
    side = box_side(xy)
    return side / math.sqrt(xy.shape[0]) if side > 0 else 1.0
