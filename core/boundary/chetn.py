"""CHETN-VI-47 steps 2 and 3: the rough boundary and its tightening, as the paper gives them.

Where the paper leaves room, this is how it is read (step by step):

Step 2, rough boundary
  * "Lines with a slope of one" through the nodes of minimum and maximum x can only be the
    vertical sides of the bounding rectangle (slope zero for y, infinite for x); the figure shows
    an axis-aligned rectangle.
  * Every node lying on a side of the rectangle is an extreme node and joins the boundary, in
    clockwise order: upper-left corner, top side left to right, upper-right corner, right side
    top to bottom, and so on. A corner that coincides with a node is that node.
  * A corner is cut by joining its two ring neighbours: the nodes on the two sides nearest to it.
    A node is "exterior" when it lies strictly on the corner's side of the cut. The exterior node
    with the greatest perpendicular distance from the cut joins the boundary; the same rule is then
    applied to each of the two new segments until no node is exterior (the paper's "repeated until
    no external nodes remain"). This is QuickHull on the corner, so the rough boundary is the
    convex hull with every node on a rectangle side kept as a vertex.

Step 3, tightening
  * Candidates are nodes that are not yet boundary nodes, on the interior side of the segment
    (the right side, as the ring runs clockwise): a node across a bay lies on the exterior side
    and joining it would make the polygon cross itself.
  * The three limits (within L of the line, between the perpendiculars at B and F, and
    d_p <= d_b and d_p <= d_f) together are the isosceles right triangle on B-F; candidates
    are tried in order of increasing d_p (ties by x, then y, so the result does not depend on
    the order of the input rows).
  * "Including it would not render other nodes external": no node (boundary node or not) may lie
    in the triangle B-P-F that the insertion cuts off, except on its new edges B-P and P-F. The
    new edges also must not touch any other boundary edge, which keeps the polygon simple (the
    paper does not say this; without it a thin polygon could cross itself).
  * The failsafe runs whenever no candidate was accepted (none in the triangle, or none
    acceptable). "Nodes within one segment length from the segment" are read with the paper's
    own first two limits: within L of the segment's line and between the perpendiculars at B and
    F (a node beyond F would make the boundary double back on itself). The average spacing is
    the mean, over B, F and those nodes, of each node's mean distance to its ten nearest
    neighbours. The node taken is the nearest to the midpoint among those nodes that are not
    boundary nodes and lie on the interior side, skipping any whose new edges would touch another
    boundary edge (at most 32 are tried).
  * When that node P leaves nodes outside, the paper's left/right rule is read as: the excluded
    nodes whose projection on B-F falls before P's are the left side, the others the right side;
    on each side the excluded node nearest the midpoint joins, with P. If nodes are still outside
    after that (the paper does not say what then), the lowest chain through the remaining
    excluded nodes joins too (a lower convex hull between consecutive joined nodes, measured from
    B-F), so that no node is ever left outside the boundary.
  * A segment that changes is analysed again with the same backward node; when it passes, its
    forward node becomes the next backward node. Passes round the ring are repeated until a whole
    pass changes nothing.
"""

from __future__ import annotations

import math
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy.spatial import cKDTree

from ..progress import Progress, as_progress
from .geometry import EdgeGrid, overlap_at_shared_end, segments_touch, typical_spacing

FAILSAFE_TRIES = 32
NEIGHBOURS = 10
EAGER_SPACING_NODES = 20000


def _orient_many(ax: float, ay: float, bx: float, by: float, xy: np.ndarray) -> np.ndarray:
    """Twice the signed area of (a, b, q) for every row q of ``xy (m, 2)``; > 0 left of a->b."""
    return (bx - ax) * (xy[:, 1] - ay) - (by - ay) * (xy[:, 0] - ax)


def _lexmin(primary: np.ndarray, xy: np.ndarray) -> int:
    """Position of the smallest ``primary``, ties broken by x then y."""
    return int(np.lexsort((xy[:, 1], xy[:, 0], primary))[0])


# --- step 2 -------------------------------------------------------------------------------------

def _rectangle_ring(xy: np.ndarray) -> Tuple[List[int], Dict[int, Tuple[float, float]]]:
    """The bounding-rectangle ring: node indices, and negative ids -1..-4 for synthetic corners
    (upper left, upper right, lower right, lower left), clockwise from the upper left."""
    x, y = xy[:, 0], xy[:, 1]
    xmin, xmax, ymin, ymax = float(x.min()), float(x.max()), float(y.min()), float(y.max())
    top = np.flatnonzero(y == ymax)
    top = top[np.argsort(x[top], kind="stable")]
    right = np.flatnonzero(x == xmax)
    right = right[np.argsort(-y[right], kind="stable")]
    bottom = np.flatnonzero(y == ymin)
    bottom = bottom[np.argsort(-x[bottom], kind="stable")]
    left = np.flatnonzero(x == xmin)
    left = left[np.argsort(y[left], kind="stable")]
    corners = {-1: (xmin, ymax), -2: (xmax, ymax), -3: (xmax, ymin), -4: (xmin, ymin)}
    # A node sitting on a corner replaces the synthetic corner node.
    on_corner = {
        -1: int(top[0]) if x[top[0]] == xmin else None,
        -2: int(top[-1]) if x[top[-1]] == xmax else None,
        -3: int(bottom[0]) if x[bottom[0]] == xmax else None,
        -4: int(bottom[-1]) if x[bottom[-1]] == xmin else None,
    }
    entries: List[int] = []
    for corner, side in ((-1, top), (-2, right), (-3, bottom), (-4, left)):
        entries.append(on_corner[corner] if on_corner[corner] is not None else corner)
        entries.extend(int(i) for i in side)
    ring: List[int] = []
    for entry in entries:
        if not ring or ring[-1] != entry:
            ring.append(entry)
    while len(ring) > 1 and ring[-1] == ring[0]:
        ring.pop()
    return ring, {c: p for c, p in corners.items() if c in ring}


def _farthest_first_chain(xy: np.ndarray, a: int, c: int, outside: np.ndarray) -> List[int]:
    """Nodes joining the boundary between ``a`` and ``c`` (in order) so that none of ``outside``
    (indices strictly left of a->c) stays outside: the farthest from the segment joins first."""
    chain: List[int] = []
    tasks: List[tuple] = [("segment", a, c, outside)]
    while tasks:
        task = tasks.pop()
        if task[0] == "node":
            chain.append(task[1])
            continue
        _, start, end, nodes = task
        if nodes.size == 0:
            continue
        sx, sy = xy[start]
        ex, ey = xy[end]
        pts = xy[nodes]
        far = nodes[_lexmin(-_orient_many(sx, sy, ex, ey, pts), pts)]
        fx, fy = xy[far]
        left_of_first = nodes[_orient_many(sx, sy, fx, fy, pts) > 0]
        left_of_second = nodes[_orient_many(fx, fy, ex, ey, pts) > 0]
        tasks.append(("segment", int(far), end, left_of_second))
        tasks.append(("node", int(far)))
        tasks.append(("segment", start, int(far), left_of_first))
    return chain


def rough_boundary(xy: np.ndarray, progress: Optional[Progress] = None) -> np.ndarray:
    """Step 2: the rough boundary of ``xy (n, 2)`` (distinct points).

    Returns ``(k,) int64`` node indices, clockwise, starting at the upper left (the leftmost
    node of the top side).
    """
    progress = as_progress(progress)
    ring, corners = _rectangle_ring(xy)
    for corner in (-1, -2, -3, -4):
        if corner not in corners:
            continue
        i = ring.index(corner)
        a, c = ring[i - 1], ring[(i + 1) % len(ring)]
        ax, ay = xy[a]
        cx, cy = xy[c]
        outside = np.flatnonzero(_orient_many(ax, ay, cx, cy, xy) > 0)
        ring[i : i + 1] = _farthest_first_chain(xy, a, c, outside)
        progress.report((-corner) / 4.0)
    top = xy[ring, 1] == xy[:, 1].max()
    start = int(np.flatnonzero(top)[np.argmin(xy[np.asarray(ring)[top], 0])])
    return np.asarray(ring[start:] + ring[:start], dtype=np.int64)


# --- step 3 -------------------------------------------------------------------------------------

class _Tightener:
    """The state of step 3: the ring as a successor map, the node tree and edge grid."""

    def __init__(self, xy: np.ndarray, ring: np.ndarray, tree: Optional[cKDTree]) -> None:
        self.xy = xy
        self.tree = tree if tree is not None else cKDTree(xy, balanced_tree=False, compact_nodes=False)
        self.is_boundary = np.zeros(xy.shape[0], dtype=bool)
        self.is_boundary[ring] = True
        order = [int(i) for i in ring]
        self.nxt: Dict[int, int] = {u: v for u, v in zip(order, order[1:] + order[:1])}
        self.mean_nn = np.full(xy.shape[0], np.nan)
        # Segments that can never change again: no candidate in their triangle and nothing the
        # failsafe may take. Candidates only ever leave (nodes join the boundary, never leave it)
        # and node spacing is fixed, so such a segment passes every later pass too.
        self.settled: set = set()
        self.neighbours = min(NEIGHBOURS, xy.shape[0] - 1)
        if xy.shape[0] <= EAGER_SPACING_NODES:
            self.mean_spacing(np.arange(xy.shape[0]))  # one query beats many small ones here
        lo = xy.min(axis=0)
        self.grid = EdgeGrid(4.0 * typical_spacing(xy, self.tree), (lo[0], lo[1]))
        for u, v in self.nxt.items():
            self.grid.add(u, self.pt(u), self.pt(v))

    def pt(self, i: int) -> Tuple[float, float]:
        return (float(self.xy[i, 0]), float(self.xy[i, 1]))

    def ball(self, centre: Tuple[float, float], radius: float) -> np.ndarray:
        found = self.tree.query_ball_point(centre, radius * (1.0 + 1e-9), return_sorted=False)
        return np.asarray(found, dtype=np.intp)

    def edge_ok(self, p: int, q: int, replaced: int) -> bool:
        """A new edge p-q touches no boundary edge but the one starting at ``replaced``, except
        at shared ends."""
        a, b = self.pt(p), self.pt(q)
        nxt = self.nxt
        for u in self.grid.near(a, b):
            if u == replaced:
                continue
            v = nxt[u]
            if u in (p, q) or v in (p, q):
                shared = u if u in (p, q) else v
                mine = q if shared == p else p
                theirs = v if shared == u else u
                if mine == theirs or overlap_at_shared_end(self.pt(shared), self.pt(mine), self.pt(theirs)):
                    return False
            elif segments_touch(a, b, self.pt(u), self.pt(v)):
                return False
        return True

    def cut_off(self, b: int, p: int, f: int, nodes: np.ndarray) -> np.ndarray:
        """Those of ``nodes`` that inserting p between b and f would leave outside: inside the
        triangle b-p-f or on b-f, but not on the new edges b-p and p-f."""
        nodes = nodes[(nodes != b) & (nodes != p) & (nodes != f)]
        pts = self.xy[nodes]
        (bx, by), (px, py), (fx, fy) = self.pt(b), self.pt(p), self.pt(f)
        inside = (
            (_orient_many(bx, by, px, py, pts) > 0)
            & (_orient_many(px, py, fx, fy, pts) > 0)
            & (_orient_many(fx, fy, bx, by, pts) >= 0)
        )
        return nodes[inside]

    def insert(self, b: int, chain: Sequence[int], f: int) -> None:
        """Replace edge b-f by b-chain-f."""
        self.grid.remove(b, self.pt(b), self.pt(f))
        previous = b
        for node in list(chain) + [f]:
            self.nxt[previous] = node
            self.grid.add(previous, self.pt(previous), self.pt(node))
            previous = node
        self.is_boundary[list(chain)] = True

    def mean_spacing(self, nodes: np.ndarray) -> np.ndarray:
        """Mean distance of each of ``nodes`` to its ten nearest neighbours (cached)."""
        values = self.mean_nn[nodes]
        missing = np.unique(nodes[np.isnan(values)])
        if missing.size:
            distances, _ = self.tree.query(self.xy[missing], k=self.neighbours + 1)
            self.mean_nn[missing] = distances[:, 1:].mean(axis=1)
            values = self.mean_nn[nodes]
        return values

    def adjust(self, b: int, f: int) -> bool:
        """Try to tighten segment b-f; True if a node joined the boundary between them."""
        if (b, f) in self.settled:
            return False
        (bx, by), (fx, fy) = self.pt(b), self.pt(f)
        dx, dy = fx - bx, fy - by
        length = math.hypot(dx, dy)
        mid = (0.5 * (bx + fx), 0.5 * (by + fy))

        near = self.ball(mid, 0.5 * length)
        rel = self.xy[near] - (bx, by)
        along = (rel[:, 0] * dx + rel[:, 1] * dy) / length
        depth = (dy * rel[:, 0] - dx * rel[:, 1]) / length  # > 0 on the interior (right) side
        in_triangle = (~self.is_boundary[near]) & (depth >= 0) & (depth <= along) & (depth <= length - along)
        candidates = near[in_triangle]
        if candidates.size:
            order = np.lexsort((self.xy[candidates, 1], self.xy[candidates, 0], depth[in_triangle]))
            for p in candidates[order]:
                p = int(p)
                if self.cut_off(b, p, f, near).size == 0 and self.edge_ok(b, p, b) and self.edge_ok(p, f, b):
                    self.insert(b, [p], f)
                    return True
        joined = self.failsafe(b, f, length, mid)
        if joined is None:
            if candidates.size == 0:
                self.settled.add((b, f))
            return False
        return joined

    def failsafe(self, b: int, f: int, length: float, mid: Tuple[float, float]) -> Optional[bool]:
        """The paper's failsafe on segment b-f: True if a node joined, False if none could,
        None if none ever can (short enough, or no node left to take)."""
        (bx, by), (fx, fy) = self.pt(b), self.pt(f)
        dx, dy = fx - bx, fy - by
        # The paper's first two limits: within L of the segment's line, between the perpendiculars.
        around = self.ball(mid, math.sqrt(1.25) * length)
        rel = self.xy[around] - (bx, by)
        along = (rel[:, 0] * dx + rel[:, 1] * dy) / length
        signed = (dy * rel[:, 0] - dx * rel[:, 1]) / length
        within = (along >= 0) & (along <= length) & (np.abs(signed) <= length)
        nearby = around[within]
        # Summed in sorted order, so the result does not depend on the order of the input rows.
        group = nearby
        for end in (b, f):
            if not (group == end).any():
                group = np.append(group, end)
        spacing = float(np.sort(self.mean_spacing(group)).mean())
        if length <= 2.0 * spacing:
            return None
        depth = signed[within]
        eligible = (~self.is_boundary[nearby]) & (depth > 0)
        options = nearby[eligible]
        if options.size == 0:
            return None
        to_mid = np.hypot(self.xy[options, 0] - mid[0], self.xy[options, 1] - mid[1])
        order = np.lexsort((self.xy[options, 1], self.xy[options, 0], to_mid))[:FAILSAFE_TRIES]
        for p in options[order]:
            p = int(p)
            if not (self.edge_ok(b, p, b) and self.edge_ok(p, f, b)):
                continue
            excluded = self.cut_off(b, p, f, nearby)
            if self.is_boundary[excluded].any():
                continue
            self.insert(b, self._failsafe_chain(b, p, f, excluded, mid), f)
            return True
        return False

    def _failsafe_chain(self, b: int, p: int, f: int, excluded: np.ndarray,
                        mid: Tuple[float, float]) -> List[int]:
        """The nodes joining between b and f when p joins and ``excluded`` would be left outside."""
        if excluded.size == 0:
            return [p]
        (bx, by), (fx, fy) = self.pt(b), self.pt(f)
        dx, dy = fx - bx, fy - by
        length = math.hypot(dx, dy)

        def frame(nodes: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
            rel = self.xy[nodes] - (bx, by)
            return (rel[:, 0] * dx + rel[:, 1] * dy) / length, (dy * rel[:, 0] - dx * rel[:, 1]) / length

        along, depth = frame(excluded)
        p_along = float(frame(np.array([p]))[0][0])
        dist_mid = np.hypot(self.xy[excluded, 0] - mid[0], self.xy[excluded, 1] - mid[1])
        forced = [p]
        for side in (along <= p_along, along > p_along):
            if side.any():
                forced.append(int(excluded[side][_lexmin(dist_mid[side], self.xy[excluded[side]])]))
        forced_along = {int(n): float(a) for n, a in zip(excluded, along)}
        forced_along[p] = p_along
        forced.sort(key=lambda n: forced_along[n])
        # Lowest chain between consecutive joined nodes, so nothing stays between it and b-f.
        stops = [b] + forced + [f]
        stop_along = [0.0] + [forced_along[n] for n in forced] + [length]
        stop_depth = [0.0] + [float(frame(np.array([n]))[1][0]) for n in forced] + [0.0]
        rest = ~np.isin(excluded, forced)
        chain: List[int] = []
        for k in range(len(stops) - 1):
            lo, hi = stop_along[k], stop_along[k + 1]
            last = k == len(stops) - 2
            pick = rest & (along >= lo) & ((along <= hi) if last else (along < hi))
            pts = sorted(zip(along[pick].tolist(), depth[pick].tolist(), excluded[pick].tolist()))
            hull = [(lo, stop_depth[k], stops[k])]
            for point in pts + [(hi, stop_depth[k + 1], stops[k + 1])]:
                while len(hull) >= 2 and (
                    (hull[-1][0] - hull[-2][0]) * (point[1] - hull[-2][1])
                    - (hull[-1][1] - hull[-2][1]) * (point[0] - hull[-2][0])
                ) <= 0:
                    hull.pop()
                hull.append(point)
            chain.extend(node for _, _, node in hull[1:])
        return [int(n) for n in chain[:-1]]

    def ring_from(self, start: int) -> np.ndarray:
        ring = [start]
        node = self.nxt[start]
        while node != start:
            ring.append(node)
            node = self.nxt[node]
        return np.asarray(ring, dtype=np.int64)


def tighten_boundary(xy: np.ndarray, ring: np.ndarray, progress: Optional[Progress] = None,
                     tree: Optional[cKDTree] = None) -> np.ndarray:
    """Step 3: tighten the clockwise ``ring (k,)`` round ``xy (n, 2)``.

    Returns the tightened ring, ``(k', ) int64`` node indices, clockwise from the same start.
    """
    progress = as_progress(progress)
    state = _Tightener(xy, ring, tree)
    start = int(ring[0])
    landmarks = {int(node): i for i, node in enumerate(ring)}
    passes = 0
    steps = 0
    position = 0.0  # how far round the original ring this pass has come
    changed = True
    while changed:
        changed = False
        passes += 1
        b = start
        while True:
            steps += 1
            if b in landmarks:
                position = landmarks[b] / len(ring)
            if steps % 256 == 0:
                # Pass p fills [1 - 2^(1-p), 1 - 2^-p] of the bar: later passes are cheap checks.
                progress.report(1.0 - 0.5 ** (passes - 1) + 0.5 ** passes * position)
            f = state.nxt[b]
            if state.adjust(b, f):
                changed = True
                continue
            b = f
            if b == start:
                break
    progress.report(1.0, f"boundary: {int(state.is_boundary.sum())} nodes after {passes} passes")
    return state.ring_from(start)


def chetn_boundary(xy: np.ndarray, progress: Optional[Progress] = None,
                   tree: Optional[cKDTree] = None) -> np.ndarray:
    """Steps 2 and 3 on ``xy (n, 2)`` (distinct points): the clockwise ring ``(k,) int64``."""
    progress = as_progress(progress)
    ring = rough_boundary(xy, progress.step(0.0, 0.05))
    return tighten_boundary(xy, ring, progress.step(0.05, 1.0), tree)
