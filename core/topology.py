"""Mesh topology: signed areas, neighbours across edges, the boundary rings of a triangle mesh
from its edges, and the polygon those rings bound."""

from __future__ import annotations

import functools
import math
from collections import defaultdict
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
import shapely

from .tasks import local_cores

# Rows (triangles, nodes, points) per block of the loops over millions of them: the temporaries
# of millions at once cost more in fresh pages than in arithmetic (the signed areas of 2M
# triangles 0.14 s at once, 0.02 s by blocks); a block's are reused by the next.
CHUNK = 1 << 16
BLOCK_THREADS = 4  # at most: the block loops are bound by memory, not arithmetic


def over_blocks(work: Callable[[int, int], object], count: int) -> list:
    """``[work(lo, hi) for each block of CHUNK rows of range(count)]``, the blocks run on a thread
    per core (up to BLOCK_THREADS): numpy lets go of Python's lock in its loops, so two cores
    take the triangle shapes of 2M triangles in 0.18-0.25 s against 0.28-0.35 s. Each block may
    write only its own rows; the results come back in block order."""
    starts = range(0, count, CHUNK)
    threads = min(local_cores(), BLOCK_THREADS, len(starts))
    if threads <= 1:
        return [work(lo, min(lo + CHUNK, count)) for lo in starts]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=threads) as pool:
        return list(pool.map(lambda lo: work(lo, min(lo + CHUNK, count)), starts))


def signed_areas(xy: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """``(m,)``: the signed area of each triangle (> 0 counter-clockwise)."""
    x, y = xy[:, 0], xy[:, 1]  # gathered from columns: faster than rows of xy
    out = np.empty(triangles.shape[0])
    for start in range(0, triangles.shape[0], CHUNK):
        part = triangles[start:start + CHUNK]
        xa, xb, xc = x[part[:, 0]], x[part[:, 1]], x[part[:, 2]]
        ya, yb, yc = y[part[:, 0]], y[part[:, 1]], y[part[:, 2]]
        out[start:start + CHUNK] = 0.5 * ((xb - xa) * (yc - ya) - (yb - ya) * (xc - xa))
    return out


class Corners:
    """Triangle corners grouped by node, computed once: per-node reductions, the directed edges
    out of each node (corner ``c`` of triangle ``c // 3`` starts the edge to the next corner),
    and each node's triangles, for ``triangles (m, 3)`` over ``n`` nodes."""

    def __init__(self, triangles: np.ndarray, n: int) -> None:
        nodes = triangles.ravel()
        # Stable, so each node's corners keep their triangle order.
        self.order = stable_order(nodes, n)
        count = np.bincount(nodes, minlength=n)
        self.node = np.repeat(np.arange(n, dtype=nodes.dtype), count)  # nodes[order], written in sequence
        self.starts = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(count, out=self.starts[1:])
        self.present = np.flatnonzero(np.diff(self.starts) > 0)
        self.first = self.starts[self.present]
        self.n = n
        self._triangles = triangles

    @functools.cached_property
    def triangle(self) -> np.ndarray:
        """``(3m,)``: the triangle of each corner, in corner order."""
        return self.order // 3

    @functools.cached_property
    def edge_end(self) -> np.ndarray:
        """``(3m,)``: the node each corner's directed edge ends at (the triangle's next corner)."""
        return _following_corners(self._triangles).ravel()[self.order]

    def reduce(self, per_corner: np.ndarray, ufunc, empty: float) -> np.ndarray:
        """``(n,)``: ``ufunc.reduceat`` of ``per_corner`` (in corner order) over each node."""
        out = np.full(self.n, empty)
        out[self.present] = ufunc.reduceat(per_corner, self.first)
        return out

    def per_node(self, per_triangle: np.ndarray, ufunc, empty: float = np.nan) -> np.ndarray:
        """``(n,)``: ``ufunc`` reduced over each node's triangles of ``per_triangle (m,)``."""
        return self.reduce(per_triangle[self.triangle], ufunc, empty)

    def incident(self, v: int) -> np.ndarray:
        """The triangles of node ``v``."""
        return self.triangle[self.starts[v]:self.starts[v + 1]]


def _spread_bits(v: np.ndarray) -> np.ndarray:
    """Interleave zeros between the 32 low bits of ``v (n,) uint64`` (bit i goes to bit 2i)."""
    v = v & np.uint64(0xFFFFFFFF)
    for shift, mask in ((16, 0x0000FFFF0000FFFF), (8, 0x00FF00FF00FF00FF), (4, 0x0F0F0F0F0F0F0F0F),
                        (2, 0x3333333333333333), (1, 0x5555555555555555)):
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v


def stable_order(keys: np.ndarray, count: int) -> np.ndarray:
    """``(k,) int64``: ``np.argsort(keys, kind="stable")`` for integer ``keys (k,)`` in ``[0,
    count)`` (the corners of a mesh by node), by a counting sort: scipy's COO to CSR conversion
    puts each key's entries in input order. 0.06-0.11 s against 0.30-0.43 s for the six million
    corners of a million nodes."""
    from scipy.sparse import coo_matrix

    if keys.size == 0:
        return np.zeros(0, dtype=np.int64)
    grouped = coo_matrix((np.ones(keys.size, dtype=np.int8), (keys, np.arange(keys.size))),
                         shape=(int(count), keys.size)).tocsr()
    return grouped.indices.astype(np.int64)


def bounds(xy: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """``(low (d,), high (d,))``: the least and greatest coordinates of ``xy (n, d)``, taken
    column by column (numpy's reductions along the first axis of an (n, 2) array are some twenty
    times slower: 25 ms against 1.3 ms at a million points)."""
    low = np.array([xy[:, k].min() for k in range(xy.shape[1])])
    high = np.array([xy[:, k].max() for k in range(xy.shape[1])])
    return low, high


def box_side(xy: np.ndarray) -> float:
    """The larger side of the bounding box of ``xy (n, 2)``."""
    low, high = bounds(xy)
    return float((high - low).max())


def spatial_order(xy: np.ndarray) -> np.ndarray:
    """``(n,) int64``: a canonical order of ``xy (n, 2)`` along a Z-order (Morton) curve, ties by
    x then y. It depends on the positions alone, and neighbours in space end up near each other
    in memory, which makes every gather over a mesh faster."""
    if xy.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    low, high = bounds(xy)
    side = float((high - low).max()) or 1.0
    cells = np.floor((xy - low) * ((2**31 - 1) / side)).astype(np.uint64)
    key = _spread_bits(cells[:, 0]) | (_spread_bits(cells[:, 1]) << np.uint64(1))
    order = np.argsort(key)
    sorted_key = key[order]
    if (sorted_key[1:] == sorted_key[:-1]).any():  # points closer than 2**-31 of the extent: rare
        order = np.lexsort((xy[:, 1], xy[:, 0], key))
    return order


def orient_counter_clockwise(xy: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """``triangles (m, 3)`` reordered so that every one runs counter-clockwise."""
    triangles = np.array(triangles, dtype=np.int64, copy=True)
    clockwise = signed_areas(xy, triangles) < 0
    triangles[clockwise, 1], triangles[clockwise, 2] = triangles[clockwise, 2], triangles[clockwise, 1].copy()
    return triangles


def edge_keys(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """``(k,) int64``: one key per undirected edge ``a (k,)`` - ``b (k,)`` over ``n`` nodes,
    ``smaller * n + larger``: sorted keys are the (smaller, larger) pairs in order, and one sort
    of them is ten times faster than ``np.unique`` on rows at a million elements."""
    return np.minimum(a, b).astype(np.int64, copy=False) * n + np.maximum(a, b)


def unique_edges(triangles: np.ndarray) -> np.ndarray:
    """``(e, 2) int64``: every edge of ``triangles (m, 3)`` once, its smaller node first, sorted."""
    if triangles.shape[0] == 0:
        return np.zeros((0, 2), dtype=np.int64)
    n = int(triangles.max()) + 1
    first = triangles.astype(np.int64, copy=False)
    second = first[:, [1, 2, 0]]
    keys = np.unique(edge_keys(first, second, n).ravel())
    return np.column_stack([keys // n, keys % n])


def triangle_neighbours(triangles: np.ndarray) -> np.ndarray:
    """``(m, 3) int64``: the triangle across the edge opposite each vertex, -1 on the outside."""
    m = triangles.shape[0]
    n = int(triangles.max()) + 1 if m else 0
    a = triangles[:, [1, 2, 0]].ravel().astype(np.int64)  # edge opposite vertex k: (k+1, k+2)
    b = triangles[:, [2, 0, 1]].ravel().astype(np.int64)
    key = edge_keys(a, b, n)
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    same = np.flatnonzero(sorted_key[1:] == sorted_key[:-1])
    neighbours = np.full(3 * m, -1, dtype=np.int64)
    first, second = order[same], order[same + 1]
    neighbours[first] = second // 3
    neighbours[second] = first // 3
    return neighbours.reshape(m, 3)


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
    key = edge_keys(edges[:, 0], edges[:, 1], int(edges.max()) + 1)
    order = np.argsort(key, kind="stable")
    same = key[order][1:] == key[order][:-1]
    shared = np.zeros(key.size, dtype=bool)
    shared[order[1:][same]] = True
    shared[order[:-1][same]] = True
    return edges[~shared]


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
    return canonical_rings(xy, [r[::-1] for r in rings])


def canonical_rings(xy: np.ndarray, rings: Sequence[np.ndarray]) -> List[np.ndarray]:
    """``rings`` (simple, over ``xy (n, 2)``) in one canonical form, whatever found them: each
    ring rotated to end at its smallest node index; exterior (clockwise) rings first, largest
    first, then holes, largest first; equal areas by smallest node."""
    rotated = []
    for ring in rings:
        ring = np.asarray(ring, dtype=np.int64)
        last = int(np.argmin(ring))
        rotated.append(np.roll(ring, ring.size - 1 - last))
    areas = [ring_area(xy, r) for r in rotated]
    order = sorted(range(len(rotated)),
                   key=lambda i: (areas[i] >= 0, areas[i] if areas[i] < 0 else -areas[i], int(rotated[i][-1])))
    return [rotated[i] for i in order]


def rings_polygon(xyz: np.ndarray, rings: Sequence[np.ndarray]):
    """The shapely Polygon or MultiPolygon bounded by ``rings`` over ``xyz (n, 2 or 3)``:
    clockwise exterior rings and counter-clockwise holes (z kept where ``xyz`` has it).

    Each hole goes to the smallest exterior ring that contains it (a lake on an island sits in
    the island's hole of the outer water, and its own islands belong to the lake).
    """
    rings = [np.asarray(r, dtype=np.int64) for r in rings]
    if not rings:
        return shapely.Polygon()
    xy = xyz[:, :2]
    areas = np.array([ring_area(xy, r) for r in rings])
    exteriors = [i for i, a in enumerate(areas) if a < 0]
    holes = [i for i, a in enumerate(areas) if a >= 0]
    shells = np.array([shapely.Polygon(xy[rings[i]]) for i in exteriors], dtype=object)
    inner_of = {k: [] for k in range(len(exteriors))}
    if holes:
        probes = shapely.points(np.array([_inner_point(xy, rings[i]) for i in holes]))
        # The shells are the query side, which shapely prepares: a large shell is tested once
        # against all the holes near it.
        shell_index, hole_index = shapely.STRtree(probes).query(shells, predicate="contains")
        owner = {}
        # Largest shell first, so that the smallest one containing the hole is written last.
        for h, k in sorted(zip(hole_index.tolist(), shell_index.tolist()), key=lambda p: (p[0], areas[exteriors[p[1]]])):
            owner[h] = k
        for h, k in sorted(owner.items()):
            inner_of[k].append(xyz[rings[holes[h]]])
    polygons = [shapely.Polygon(xyz[rings[i]], inner_of[k]) for k, i in enumerate(exteriors)]
    return polygons[0] if len(polygons) == 1 else shapely.MultiPolygon(polygons)


def _inner_point(xy: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """A point just inside a hole ring: the midpoint of its first edge, nudged into the hole."""
    a, b = xy[ring[0]], xy[ring[1]]
    middle = 0.5 * (a + b)
    normal = np.array([-(b - a)[1], (b - a)[0]])  # left of a->b: inside a counter-clockwise ring
    return middle + 1e-6 * normal


def bandwidth(triangles: np.ndarray) -> int:
    """The largest difference of node numbers joined by an element edge: what AdH's solver
    works through, since it does not renumber."""
    if triangles.shape[0] == 0:
        return 0
    return int(max(np.abs(triangles[:, a] - triangles[:, b]).max() for a, b in ((0, 1), (1, 2), (2, 0))))


def bandwidth_order(triangles: np.ndarray, n: int, canonical: Optional[np.ndarray] = None,
                    rings: Optional[Sequence[np.ndarray]] = None) -> np.ndarray:
    """``(n,) int64``: a node order of small bandwidth (reverse Cuthill-McKee, scipy's), run on the
    nodes in their ``canonical (n,)`` order (default: as numbered, when that is already the
    canonical spatial order), so the numbering depends on the mesh alone and not on the order its
    nodes came in. ``rings``: the boundary rings of ``triangles`` (node arrays, not closed), where
    known: the same order from half the entries (0.3 s less at a million nodes)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    if canonical is not None:
        rank = np.empty(n, dtype=np.int64)
        rank[canonical] = np.arange(n)
        triangles = rank[triangles]
        rings = None if rings is None else [rank[ring] for ring in rings]
    # Each edge once per direction, neighbour lists sorted by node (to CSR, scipy merges repeated
    # entries and sorts each row): RCM breaks ties by that order, so the numbering depends on the
    # mesh, not on the order of its triangles. An inner edge is its two elements' directed edges;
    # a boundary edge is one element's, and the rings give it both ways.
    if rings is None:
        rows = triangles[:, [0, 1, 2, 1, 2, 0]].ravel()
        cols = triangles[:, [1, 2, 0, 0, 1, 2]].ravel()
    else:
        ring_from = np.concatenate([np.asarray(ring) for ring in rings]) if rings else np.zeros(0, np.int64)
        ring_to = np.concatenate([np.roll(ring, -1) for ring in rings]) if rings else np.zeros(0, np.int64)
        rows = np.concatenate([triangles.ravel(), ring_from, ring_to])
        cols = np.concatenate([_following_corners(triangles).ravel(), ring_to, ring_from])
    graph = coo_matrix((np.ones(rows.size, dtype=np.int8), (rows, cols)), shape=(n, n)).tocsr()
    result = reverse_cuthill_mckee(graph, symmetric_mode=True).astype(np.int64)
    return result if canonical is None else canonical[result]


def _following_corners(triangles: np.ndarray) -> np.ndarray:
    """``(m, 3)``: each corner's next corner in its triangle, column by column (a (m, 3) fancy
    index is several times slower)."""
    following = np.empty_like(triangles)
    following[:, 0], following[:, 1], following[:, 2] = triangles[:, 1], triangles[:, 2], triangles[:, 0]
    return following
