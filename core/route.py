"""Vessel routing on a mesh: the job AutoMesh was built for (ROAMS's routing toolbox "uses the
nodal connectivity of a finite-element mesh to determine an initial vessel route as part of an
A* search between user-specified locations").

A node is navigable when its water depth is at least the draft plus the under-keel clearance,
an edge when both its nodes are, an element when its three nodes are: with depth linear inside
an element (as the finite elements have it), a navigable element is deep enough everywhere.
The route is the shortest path over navigable edges (A* with the straight-line distance to the
end as its heuristic), then shortened inside navigable elements by pulling it straight wherever
a straight line stays in them ("string pulling"), so it does not zig-zag along mesh edges and
never leaves water that is deep enough. The controlling depth is the bottleneck of the best
passage between the two points: the deepest depth that connects them at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np

from .mesh import Mesh
from .topology import edge_keys


@dataclass(frozen=True)
class Route:
    """``path (k, 2)``: the route's vertices from start to end; ``length`` (mesh units);
    ``min_depth``: the smallest water depth along it; ``controlling_depth``: the deepest water
    depth that links start and end at all, ``controlling_at (2,)`` where it is; ``snapped``:
    how far the start and the end were moved to a navigable node (0 when not moved)."""

    path: np.ndarray
    length: float
    min_depth: float
    controlling_depth: float
    controlling_at: np.ndarray
    snapped: Tuple[float, float]
    node_path: np.ndarray


class NoRouteError(ValueError):
    """No passage deep enough; the message names the controlling depth and where it is."""


class _Graph:
    """The mesh as a graph: its undirected edges (``a < b``, lengths), its elements' neighbours
    (``(M, 3)``, across the edge opposite each corner, -1 outside), both from one sort of the
    elements' edges, and the elements round the nodes a route passes (on demand)."""

    def __init__(self, mesh: Mesh) -> None:
        triangles = mesh.triangles
        n = mesh.nodes.shape[0]
        m = triangles.shape[0]
        first = triangles[:, [1, 2, 0]].ravel()  # the edge opposite corner k joins corners k+1, k+2
        second = triangles[:, [2, 0, 1]].ravel()
        key = edge_keys(first, second, n)
        order = np.argsort(key)
        sorted_key = key[order]
        new = np.ones(sorted_key.size, dtype=bool)
        new[1:] = sorted_key[1:] != sorted_key[:-1]
        self.a, self.b = np.divmod(sorted_key[new], n)
        self.length = np.hypot(*(mesh.nodes[self.a, :2] - mesh.nodes[self.b, :2]).T)
        shared = np.flatnonzero(~new)  # the second of two equal keys: an interior edge
        neighbours = np.full(3 * m, -1, dtype=np.int64)
        neighbours[order[shared]] = order[shared - 1] // 3
        neighbours[order[shared - 1]] = order[shared] // 3
        self.neighbours = neighbours.reshape(m, 3)
        self.n = n
        self.xy = mesh.nodes[:, :2]
        self.triangles = triangles
        self._incident: dict = {}

    def prepare_incident(self, nodes: np.ndarray) -> None:
        """Find the elements round each of ``nodes`` in one pass over the elements."""
        wanted = np.zeros(self.n, dtype=bool)
        wanted[nodes] = True
        rows, corners = np.nonzero(wanted[self.triangles])
        owner = self.triangles[rows, corners]
        order = np.argsort(owner, kind="stable")
        owner, rows = owner[order], rows[order]
        bounds = np.flatnonzero(np.diff(owner)) + 1
        for group in np.split(np.arange(owner.size), bounds):
            if group.size:
                self._incident[int(owner[group[0]])] = rows[group]

    def incident(self, node: int) -> np.ndarray:
        """The elements with ``node`` as a corner."""
        if node not in self._incident:
            self.prepare_incident(np.array([node]))
        return self._incident.get(node, np.zeros(0, dtype=np.int64))

    def matrix(self, weights: np.ndarray, keep: np.ndarray):
        """The symmetric sparse matrix of the edges ``keep`` with ``weights``."""
        from scipy.sparse import coo_matrix

        a, b, w = self.a[keep], self.b[keep], weights[keep]
        return coo_matrix((np.concatenate([w, w]), (np.concatenate([a, b]), np.concatenate([b, a]))),
                          shape=(self.n, self.n)).tocsr()


def water_depth(mesh: Mesh, water_level: float = 0.0, depth: Optional[np.ndarray] = None) -> np.ndarray:
    """``(N,)``: the water depth at each node: ``depth`` where given (e.g. AdH's computed depth),
    else ``water_level`` minus the bed elevation."""
    if depth is not None:
        depth = np.asarray(depth, dtype=np.float64)
        if depth.shape != (mesh.nodes.shape[0],):
            raise ValueError(f"the depth dataset has {depth.size} values for {mesh.nodes.shape[0]} mesh nodes; "
                             "choose a dataset defined on the vertices of this mesh")
        return np.where(np.isfinite(depth), depth, -np.inf)
    return float(water_level) - mesh.bed_elevation


def controlling_depth(graph: _Graph, depth: np.ndarray, start: int, end: int) -> Tuple[float, np.ndarray]:
    """``(depth, (x, y))``: the bottleneck of the deepest passage between nodes ``start`` and
    ``end`` (the largest d such that nodes of depth >= d link them), and where it is: the path
    in the maximum spanning tree of edge depths (min of their two nodes) has it."""
    from scipy.sparse.csgraph import breadth_first_order, minimum_spanning_tree

    edge_depth = np.minimum(depth[graph.a], depth[graph.b])
    finite = np.isfinite(edge_depth)
    # A maximum spanning tree as scipy's minimum one, on positive weights (zeros mean "no edge").
    top = float(edge_depth[finite].max()) if finite.any() else 0.0
    from scipy.sparse import coo_matrix

    weight = top - edge_depth[finite] + 1.0
    edges = coo_matrix((weight, (graph.a[finite], graph.b[finite])), shape=(graph.n, graph.n)).tocsr()
    tree = minimum_spanning_tree(edges)  # each edge given once: undirected for scipy
    tree = tree + tree.T
    _, predecessors = breadth_first_order(tree, start, directed=False, return_predecessors=True)
    if end != start and predecessors[end] < 0:
        return -math.inf, graph.xy[end]
    node, worst, where = end, min(depth[start], depth[end]), graph.xy[end if depth[end] < depth[start] else start]
    while node != start:
        before = predecessors[node]
        edge = min(depth[node], depth[before])
        if edge < worst:
            worst, where = edge, 0.5 * (graph.xy[node] + graph.xy[before])
        node = before
    return float(worst), np.asarray(where, dtype=np.float64)


def shortest_path(graph: _Graph, navigable: np.ndarray, start: int, end: int) -> Optional[np.ndarray]:
    """The node path of the shortest route over navigable edges, by A* with the straight-line
    heuristic: Dijkstra (scipy's, in C) on the edge lengths reduced by that potential,
    ``w(u, v) - h(u) + h(v)`` with ``h`` the distance to ``end``, which visits nodes in A*'s
    order and gives its path. None when ``end`` cannot be reached."""
    from scipy.sparse.csgraph import dijkstra

    keep = navigable[graph.a] & navigable[graph.b]
    h = np.hypot(*(graph.xy - graph.xy[end]).T)
    a, b, w = graph.a[keep], graph.b[keep], graph.length[keep]
    from scipy.sparse import coo_matrix

    # Reduced costs for both directions; the tiny floor keeps zero-cost edges in the sparse matrix.
    forward = np.maximum(w - h[a] + h[b], 0.0) + 1e-12
    backward = np.maximum(w - h[b] + h[a], 0.0) + 1e-12
    matrix = coo_matrix((np.concatenate([forward, backward]), (np.concatenate([a, b]), np.concatenate([b, a]))),
                        shape=(graph.n, graph.n)).tocsr()
    distances, predecessors = dijkstra(matrix, directed=True, indices=start, return_predecessors=True)
    if not np.isfinite(distances[end]):
        return None
    path = [end]
    while path[-1] != start:
        path.append(int(predecessors[path[-1]]))
    return np.asarray(path[::-1], dtype=np.int64)


def _orient(a, b, c) -> float:
    """Twice the signed area of a, b, c (pairs of floats): > 0 when c is left of a -> b."""
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _crossings(graph: _Graph, open_element: np.ndarray, p, q, first: int) -> Optional[List[Tuple[int, int, float]]]:
    """Walk the straight line p -> q (pairs of floats) through elements from ``first`` (an
    element holding p); the edges it crosses as ``(node a, node b, fraction along a -> b)``, or
    None when it leaves the elements ``open_element`` allows, or meets a node on its way (then
    the caller keeps the mesh path: never a guess). Plain floats: one element at a time, NumPy's
    scalars would cost ten times more."""
    triangles, neighbours, xy = graph.triangles, graph.neighbours, graph.xy
    crossed: List[Tuple[int, int, float]] = []
    element, came_from = first, -1
    length2 = (q[0] - p[0]) ** 2 + (q[1] - p[1]) ** 2
    for _ in range(triangles.shape[0]):
        corners = triangles[element].tolist()
        points = xy[corners].tolist()
        if min(_orient(points[k], points[(k + 1) % 3], q) for k in range(3)) >= 0:
            return crossed  # q inside (or on the edge of) this element
        across = neighbours[element].tolist()
        exit_edge = None
        for k in range(3):  # the edge opposite corner k joins corners k+1, k+2
            if came_from >= 0 and across[k] == came_from:
                continue
            u, v = points[(k + 1) % 3], points[(k + 2) % 3]
            su, sv = _orient(p, q, u), _orient(p, q, v)
            if su == 0 or sv == 0:
                for r, side in ((u, su), (v, sv)):
                    t = ((r[0] - p[0]) * (q[0] - p[0]) + (r[1] - p[1]) * (q[1] - p[1])) / length2
                    if side == 0 and 0.0 < t < 1.0:
                        return None  # through a node
                continue
            if (su > 0) != (sv > 0) and _orient(u, v, q) < 0:
                exit_edge = k
                crossed.append((corners[(k + 1) % 3], corners[(k + 2) % 3], su / (su - sv)))
                break
        if exit_edge is None:
            return None
        following = across[exit_edge]
        if following < 0 or not open_element[following]:
            return None
        element, came_from = following, element
    return None


def _sight(graph: _Graph, open_element: np.ndarray, p: np.ndarray, q: np.ndarray, anchor: Tuple[str, int]):
    """The crossings of the straight line from p to q through open elements, or None. ``anchor``:
    ``("node", n)`` when p is node n, ``("element", e)`` when p lies inside element e."""
    kind, index = anchor
    p, q = (float(p[0]), float(p[1])), (float(q[0]), float(q[1]))
    if kind == "element":
        return _crossings(graph, open_element, p, q, index)
    for element in graph.incident(index).tolist():
        if not open_element[element]:
            continue
        corners = graph.triangles[element].tolist()
        k = corners.index(index)
        u, v = graph.xy[corners[(k + 1) % 3]].tolist(), graph.xy[corners[(k + 2) % 3]].tolist()
        # q's direction within this element's angle at p (between the edges p->u and p->v).
        if _orient(p, u, q) >= 0 and _orient(p, v, q) <= 0:
            found = _crossings(graph, open_element, p, q, element)
            if found is not None:
                return found
    return None


def pull_string(graph: _Graph, open_element: np.ndarray, stops: List[Tuple[np.ndarray, Tuple[str, int]]]) -> List[int]:
    """Indices into ``stops`` (``(xy (2,), anchor)`` along the mesh path) kept by shortening it:
    from each kept stop the route jumps as far along the path as a straight line stays in open
    elements, found by doubling the jump while it does and halving back (each jump taken is
    one that was walked and seen clear). Consecutive stops are always joined (a mesh edge)."""

    def clear(i: int, j: int) -> bool:
        return _sight(graph, open_element, stops[i][0], stops[j][0], stops[i][1]) is not None

    kept = [0]
    i, last = 0, len(stops) - 1
    while i < last:
        good, step = i + 1, 1
        bad = None
        while good < last:  # doubling
            probe = min(i + 2 * step, last)
            if clear(i, probe):
                good, step = probe, 2 * step
            else:
                bad = probe
                break
        while bad is not None and bad - good > 1:  # halving between the last clear and the first blocked
            middle = (good + bad) // 2
            if clear(i, middle):
                good = middle
            else:
                bad = middle
        kept.append(good)
        i = good
    return kept


def _depth_along(graph: _Graph, open_element: np.ndarray, depth: np.ndarray, stops, kept: List[int],
                 depth_at) -> float:
    """The smallest depth along the pulled route: at its vertices and where it crosses edges
    (depth is linear inside an element, so its minimum on a segment is at one of those)."""
    smallest = min(depth_at(stops[k]) for k in kept)
    for i, j in zip(kept[:-1], kept[1:]):
        for u, v, t in _sight(graph, open_element, stops[i][0], stops[j][0], stops[i][1]) or []:
            smallest = min(smallest, float(depth[u] + t * (depth[v] - depth[u])))
    return smallest


def _containing_element(graph: _Graph, point: np.ndarray) -> int:
    """The element that holds ``point`` (on its edge counts), or -1 outside the mesh."""
    p = graph.xy[graph.triangles]
    inside = np.ones(graph.triangles.shape[0], dtype=bool)
    for k in range(3):
        a, b = p[:, k], p[:, (k + 1) % 3]
        inside &= (b[:, 0] - a[:, 0]) * (point[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (point[0] - a[:, 0]) >= 0
    found = np.flatnonzero(inside)
    return int(found[0]) if found.size else -1


def _interpolated(graph: _Graph, depth: np.ndarray, element: int, point: np.ndarray) -> float:
    """The depth at ``point`` inside ``element``, linear between its corners."""
    a, b, c = graph.xy[graph.triangles[element]].tolist()
    point = (float(point[0]), float(point[1]))
    weights = np.array([_orient(b, c, point), _orient(c, a, point), _orient(a, b, point)]) / _orient(a, b, c)
    return float(weights @ depth[graph.triangles[element]])


def _place(graph: _Graph, water: np.ndarray, navigable: np.ndarray, needed: float, point: np.ndarray,
           label: str, tolerance: float):
    """``(node, stop or None, snapped distance)``: where a route from or to ``point`` joins the
    graph. A point in a navigable element joins at its nearest corner, the point itself being
    the route's end (a straight step inside that element); else the nearest navigable node
    within ``tolerance``; else an error that says why and what to do."""
    element = _containing_element(graph, point)
    if element >= 0 and navigable[graph.triangles[element]].all():
        corners = graph.triangles[element]
        node = int(corners[np.argmin(np.hypot(*(graph.xy[corners] - point).T))])
        return node, (point, ("element", element)), 0.0
    candidates = np.flatnonzero(navigable)
    distance = np.hypot(*(graph.xy[candidates] - point).T)
    best = int(np.argmin(distance))
    if distance[best] <= tolerance:
        return int(candidates[best]), None, float(distance[best])
    if element < 0:
        where = "outside the mesh"
    else:
        shallowest = float(water[graph.triangles[element]].min())
        where = (f"in an element whose shallowest node has {shallowest:.2f} m of water, less than the {needed:g} m "
                 "needed (land or shallows)")
    raise ValueError(f"the {label} point ({point[0]:.1f}, {point[1]:.1f}) lies {where}; the nearest node with "
                     f"{needed:g} m of water is {distance[best]:.0f} m away: move the point, or set SNAP_TOLERANCE to "
                     f"at least {math.ceil(distance[best])} m to {'start' if label == 'start' else 'end'} at that node")


def vessel_route(mesh: Mesh, start: np.ndarray, end: np.ndarray, *, draft: float, under_keel: float = 0.5,
                 water_level: float = 0.0, depth: Optional[np.ndarray] = None,
                 snap_tolerance: float = 0.0) -> Route:
    """The route of a vessel of ``draft`` (m) with ``under_keel`` clearance from ``start (2,)``
    to ``end (2,)`` (mesh coordinates) over water ``water_level - bed`` deep (or ``depth`` per
    node). A point in an element deep enough is taken as it is; one elsewhere goes to the
    nearest navigable node within ``snap_tolerance`` (m), else it is an error. Raises
    :class:`NoRouteError` (a ``ValueError``) naming the controlling depth and where it is when no
    passage is deep enough."""
    for name, value in (("draft", draft), ("under-keel clearance", under_keel), ("water level", water_level),
                        ("snap tolerance", snap_tolerance)):
        if not math.isfinite(value):
            raise ValueError(f"the {name} must be a number, not {value!r}")
    if draft < 0 or under_keel < 0 or snap_tolerance < 0:
        raise ValueError("the draft, the under-keel clearance and the snap tolerance must be zero or more metres")
    water = water_depth(mesh, water_level, depth)
    needed = draft + under_keel
    navigable = water >= needed
    if not navigable.any():
        raise NoRouteError(f"no node of the mesh has {needed:g} m of water (draft {draft:g} + clearance {under_keel:g}); "
                      f"the deepest is {np.max(water):.2f} m: reduce DRAFT or raise WATER_LEVEL")
    graph = _Graph(mesh)
    places = [_place(graph, water, navigable, needed, np.asarray(point, dtype=np.float64)[:2], label, snap_tolerance)
              for label, point in (("start", start), ("end", end))]
    (first, first_stop, first_snap), (last, last_stop, last_snap) = places
    bottleneck, where = controlling_depth(graph, water, first, last)
    nodes = shortest_path(graph, navigable, first, last) if bottleneck >= needed else None
    if nodes is None:
        raise NoRouteError(f"no route for a draft of {draft:g} m with {under_keel:g} m clearance ({needed:g} m of water): "
                      f"the deepest passage is {bottleneck:.2f} m, at ({where[0]:.1f}, {where[1]:.1f}); "
                      "reduce DRAFT (or UNDER_KEEL) or raise WATER_LEVEL")
    open_element = navigable[graph.triangles].all(axis=1)
    stops = ([first_stop] if first_stop is not None else []) + [(graph.xy[v], ("node", int(v))) for v in nodes] + \
        ([last_stop] if last_stop is not None else [])

    def depth_at(stop) -> float:
        kind, index = stop[1]
        return float(water[index]) if kind == "node" else _interpolated(graph, water, index, stop[0])

    graph.prepare_incident(nodes)
    kept = pull_string(graph, open_element, stops)
    path = np.array([stops[k][0] for k in kept])
    length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(kept) > 1 else 0.0
    return Route(path=path, length=length, min_depth=_depth_along(graph, open_element, water, stops, kept, depth_at),
                 controlling_depth=bottleneck, controlling_at=where, snapped=(first_snap, last_snap), node_path=nodes)
