"""The adaptive boundary: carve the water out of the Delaunay triangulation by local spacing.

The paper traces a boundary and then filters the triangulation. This method works the other way
round: every Delaunay triangle is judged against the node spacing round it, and the boundary is
whatever edges the kept triangles leave. So it finds several water bodies and islands (holes),
follows meshes whose spacing changes by orders of magnitude, and survey lines whose soundings
are close along a line and far across. All of it is array work on the triangulation, except the
repairs, which visit only the few nodes that need them. The constants named below are defined,
with their meaning and how they were chosen, at the top of the module.

1. Spacing of a node (:func:`node_spacings`). Its element size (the longest edge of its
   smallest well-shaped triangle, circumradius under WELL_SHAPED_RADIUS of the longest edge),
   or the distance to its DENSITY_NEIGHBOUR-th nearest node where that is larger (in an
   irregular scatter the smallest triangle round a node is much smaller than the spacing).
   Land has no nodes, so a shore node's nearest nodes all lie in the water. On a survey track
   (its TRACK_NEIGHBOURS nearest nodes lie in a line, flatness under TRACK_FLATNESS) whose next
   track is more than TRACK_MIN_ANISOTROPY spacings away, the spacing is the distance to that
   track: the nearest Delaunay neighbour off the line (sine above TRACK_OFF_LINE_SINE), edges
   shorter than TRACK_NEAR_DUPLICATE of the along-track spacing (GPS noise) ignored, and at most
   TRACK_MAX_ANISOTROPY times the sounding spacing (tracks further apart are separate tracks,
   not a survey of the water between them). A sounding hidden in its track's noise (on a line,
   with no Delaunay edge off it) takes the median spacing of the track soundings among its
   nearest whose edge to the next track ends on a line too (:func:`_lend_track_spacing`: a
   track faces a track, where a creek's bank faces the land's far shore). Never more than
   SPACING_CAP times the median
   spacing of its nearest nodes: at the head of a narrow inlet or cove a node has no small
   well-shaped triangle, and its element would be one across the land. And where it is more
   than TRACK_MAX_ANISOTROPY times the distance to its farthest nearest node, never more than
   SPACING_CAP times the largest of theirs so capped: at the end of a lone track up a channel
   most of the nearest nodes have such an element (a survey's only well-shaped triangles are
   the zigzags of its noise, and one across the land), and their median is no guard.
2. Too big (:func:`too_big`). A triangle whose circumradius (the empty disk Delaunay
   guarantees) exceeds TOO_BIG_RADIUS times the spacing of its coarsest corner, or whose longest
   edge exceeds TOO_BIG_EDGE times it. The coarsest corner, so that an abrupt change of spacing
   (a fine channel survey beside a coarse model) does not look like land.
3. Levee strips (:func:`thin_triangles`, :func:`levee_strips`). Two rows of nodes closer
   together than the element size (the banks of a levee, a jetty, a breakwater) leave a strip of
   triangles that are thin for their place, each corner with its other bank (the nearest node
   off its line, sine above LEVEE_OFF_ROW_SINE) closer than LEVEE_BANK_DISTANCE of its element
   size, in strips of at least LEVEE_STRIP_TRIANGLES. Where the banks' nodes are staggered, the
   nearest node across is further than the banks are apart, so a strip is also a chain of caps:
   triangles thin for their place (under LEVEE_CHAIN_THINNESS) whose one bank edge (at least
   LEVEE_BANK_EDGE of their longest) faces water (a triangle neither thin nor too big), and
   whose two other edges cross to the next caps of the chain; up to LEVEE_CHAIN_GAP thin
   triangles in a row between links (where a bank faces a thin water triangle) join it. Between
   survey tracks the thin triangles are needles whose long edges cross to the next track and
   face other needles, so they never form such a chain.
   Removal runs along a strip but not out of it: the triangles beside a levee are judged from
   the outside, as everywhere. After the carving (rule 4) the chains are looked for once more,
   with the triangles too big for their place that the carving kept counted as water (beside a
   levee between two waters, a scatter often leaves such a gap along a bank); the strips found
   then that touch a removed triangle are removed too. A levee has water on both banks: a strip
   whose removal left more than LEVEE_STRANDED of its nodes in no triangle lies along a shore
   (the first two rows of a survey of cross-sections, whose ends along a bank are closer to
   their second soundings than to each other), and is water again but for its triangles too big
   for their place.
4. Carving (:func:`carve`). Removal starts at the convex hull, at island seeds
   (:func:`island_seeds`: at least ISLAND_SEED_TRIANGLES neighbouring triangles whose longest
   edge exceeds ISLAND_EDGE times their coarsest spacing) and at levee strips, and spreads to
   neighbouring triangles that are too big or in a levee strip. A big triangle deep in the water
   with normal water all round stays, but for the islands of a regular scatter
   (:func:`quiet_islands`): a group of too-big triangles the carving kept whose largest empty
   disk is wider than QUIET_ISLAND_RADIUS times the spacing just round it, where the nodes
   nearby are neither survey tracks nor a random scatter (whose voids look like islands
   everywhere). There the water's triangles are all near their spacing, so an island three
   elements wide stands out, though its fill triangles are too short to seed an island (one two
   elements wide leaves the void of a node missing from a grid, and stays meshed).
5. Repair. A lone removed triangle with water all round is kept again. A node left in no
   triangle gets back its best-shaped one, but never one too large for a repair: larger (as an
   element: the side of the equilateral triangle of its area) than REPAIR_MAX times the median
   spacing of its nodes' nearest nodes, or longer than that with a point of its longest edge
   further than REPAIR_VOID of that spacing from every node (a sliver from the ends of survey
   lines across a cape to a track beyond it: small in area, but it spans the land). A node that
   only such a wedge over land would mesh is left isolated, and reported. A node where two
   parts of the mesh touch at one point (a bow-tie, which solvers reject) is mended by the
   change of least area: keeping a gap (a run of removed triangles between two kept fans round
   the node), or dropping a dangling fan of one or two; the triangles of a long levee strip (at
   least LEVEE_LONG_STRIP) count LEVEE_REPAIR_WEIGHT times their area, so that at a bend or
   fork of the strip the triangle at the elbow goes rather than the strip coming back. A
   triangle changes once in that pass.
   The bow-ties left are mended by keeping their smallest gap where it holds no triangle too
   large for a repair; else by dropping the dangling fan of least area (never one dropped
   before, so the pass ends) where that costs less area than keeping any gap, leaving at most
   MAX_ISOLATED_BY_FAN nodes in no triangle (isolated, reported); else by keeping the cheapest
   gap. A drop spares a wedge, and the drops it entails (where it made a bow-tie next door) may
   together cost no more than that wedge's area. A pocket of removed triangles that such a
   repair closed off, holding no island seed or levee strip, is kept again.

``tightness`` (default 1) scales TOO_BIG_RADIUS, TOO_BIG_EDGE, ISLAND_EDGE and
QUIET_ISLAND_RADIUS: the one knob. Below 1 the boundary hugs the nodes more tightly (more
islands open, more risk of cutting narrow water), above 1 it is looser. Ties are broken by
coordinates, so the result does not depend on the order of the nodes.
"""

from __future__ import annotations

import heapq
from typing import List, Optional, Tuple

import numpy as np
from scipy.spatial import cKDTree

from ..progress import Progress, as_progress
from ..topology import boundary_edges_of, spatial_order, triangle_neighbours

# Every constant below was chosen on the fidelity benchmark (bench/bench_fidelity.py: the real
# meshes of ../shared/data/real and the synthetic cases of tools/synthetic.py) as the value that
# kept every case's iou highest with one setting for all. Ratios are dimensionless: lengths are
# measured in node spacings, so the rules hold at any survey density.

# 1. Spacing of a node.
WELL_SHAPED_RADIUS = 0.75  # circumradius / longest edge of a "well-shaped" triangle (largest angle under ~138 deg)
DENSITY_NEIGHBOUR = 4  # the k-th nearest node whose distance is the spacing floor in an irregular scatter
TRACK_NEIGHBOURS = 8  # nearest nodes whose main axis is a node's own survey line
TRACK_FLATNESS = 0.1  # minor / major variance of those nodes below which they lie on a line (a track)
TRACK_OFF_LINE_SINE = 0.8  # sine of 53 deg: an edge this far off the line reaches the next track
TRACK_NEAR_DUPLICATE = 0.25  # of the along-track spacing: shorter edges are GPS noise, in any direction
TRACK_MIN_ANISOTROPY = 3.0  # next track / sounding spacing above which the track spacing sets the scale
TRACK_MAX_ANISOTROPY = 30.0  # beyond this many sounding spacings tracks are separate, not one survey
SPACING_CAP = 2.5  # a node's spacing is at most this times the median spacing of its nearest nodes

# 2. Too big (both scaled by ``tightness``).
TOO_BIG_RADIUS = 0.8  # circumradius / coarsest corner spacing above which a triangle is too big
TOO_BIG_EDGE = 1.3  # longest edge / coarsest corner spacing above which a triangle is too big

# 3. Levee strips: the thin triangles between two close rows of nodes.
LEVEE_THINNESS = 0.45  # height over the longest edge / median corner element size below which a triangle is thin
LEVEE_OFF_ROW_SINE = 0.5  # sine of 30 deg: an edge this far off a node's line reaches the other bank
LEVEE_BANK_DISTANCE = 0.6  # other bank / element size below which a node's other bank is close
LEVEE_STRIP_TRIANGLES = 8  # thin triangles side by side that make a strip (fewer are scatter quirks)
LEVEE_CHAIN_THINNESS = 0.5  # height over the longest edge / median corner element size of a cap in a chain
LEVEE_BANK_EDGE = 0.9  # of a triangle's longest edge: an edge this long can lie along a bank
LEVEE_CHAIN_GAP = 3  # links missing in a row that a chain bridges (where a bank faces a thin water triangle)
LEVEE_STRANDED = 0.25  # share of a removed strip's nodes left in no triangle above which it lies along a shore
#   (a strip along a shore strands its outer row, about half its nodes; a levee between two waters none)

# 5. Repairs.
REPAIR_MAX = 3.0  # element size / the spacing round its nodes above which a repair never keeps a triangle
REPAIR_VOID = 0.75  # of that spacing: a point of a repair's long edge this far from every node is over land
#   (in water every point is nearer a node than that: the circumradius of a well-shaped element)
MAX_ISOLATED_BY_FAN = 2  # nodes a bow-tie repair may leave isolated rather than keep a wedge over land
#   (on the Coos Bay survey such a fan is a track's last sliver or two, with a sounding or two)
LEVEE_LONG_STRIP = 32  # triangles: a levee strip this long is no scatter quirk (those in random nodes have at most 15)
LEVEE_REPAIR_WEIGHT = 10.0  # a long strip's triangles count this times their area when a bow-tie repair chooses

# 4. Island seeds (the edge ratio scaled by ``tightness``), and the islands of a regular scatter.
ISLAND_EDGE = 2.5  # longest edge / coarsest corner spacing of a triangle that can seed an island
ISLAND_SEED_TRIANGLES = 3  # such triangles side by side that make an island (one alone is a quirk)
QUIET_ISLAND_RADIUS = 1.15  # largest circumradius / mean spacing just round a group: wider than this is an island
#   (a node missing from a regular grid leaves 1.0-1.05; islands three elements wide 1.25-1.37)
QUIET_SPREAD = 2.25  # largest / smallest spacing of the group's nodes: more is a change of spacing, not an island
QUIET_RADIUS = 8.0  # mean spacings of its nodes beyond the group: the neighbourhood that must be regular
QUIET_NEAREST = 0.72  # second-nearest distance / spacing under which a node is on a survey track (at most half may be)
QUIET_RATE = 0.3  # share of the neighbourhood's nodes on other such triangles: a random scatter has 0.39 or more


def triangle_shape(xy: np.ndarray, triangles: np.ndarray,
                   out: Optional[dict] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(longest edge, circumradius, height over the longest edge)``, each ``(m,)``. ``out``: a
    dict to receive ``edges (m, 3)``, the length of the edge opposite each corner."""
    x, y = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])  # gathers from strided columns are slower
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    ax, ay, bx, by, cx, cy = x[a], y[a], x[b], y[b], x[c], y[c]
    la = np.hypot(cx - bx, cy - by)  # the edge opposite each corner
    lb = np.hypot(ax - cx, ay - cy)
    lc = np.hypot(bx - ax, by - ay)
    area = 0.5 * np.abs((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))
    longest = np.maximum(np.maximum(la, lb), lc)
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = la * lb * lc / (4.0 * area)
        height = 2.0 * area / longest
    if out is not None:
        out["edges"] = np.column_stack([la, lb, lc])
    return longest, np.nan_to_num(radius, nan=np.inf, posinf=np.inf), np.nan_to_num(height)


class _Corners:
    """Triangle corners grouped by node, computed once: per-node reductions, the directed edges
    out of each node (corner ``c`` of triangle ``c // 3`` starts the edge to the next corner),
    and each node's triangles."""

    def __init__(self, triangles: np.ndarray, n: int) -> None:
        nodes = triangles.ravel()
        # Stable, so each node's corners keep their triangle order (timsort is near linear on
        # the runs a spatially ordered mesh has).
        self.order = np.argsort(nodes, kind="stable")
        self.node = nodes[self.order]
        self.starts = np.searchsorted(self.node, np.arange(n + 1))
        self.present = np.flatnonzero(np.diff(self.starts) > 0)
        self.first = self.starts[self.present]
        self.n = n
        self.edge_end = triangles[:, [1, 2, 0]].ravel()[self.order]

    def reduce(self, per_corner: np.ndarray, ufunc, empty: float) -> np.ndarray:
        """``(n,)``: ``ufunc.reduceat`` of ``per_corner`` (in corner order) over each node."""
        out = np.full(self.n, empty)
        out[self.present] = ufunc.reduceat(per_corner, self.first)
        return out

    def per_node(self, per_triangle: np.ndarray, ufunc, empty: float = np.nan) -> np.ndarray:
        return self.reduce(per_triangle[self.order // 3], ufunc, empty)

    def incident(self, v: int) -> np.ndarray:
        return self.order[self.starts[v]:self.starts[v + 1]] // 3


class _Star:
    """Triangles round each node, for the repairs: incidence lists and rotation via neighbours."""

    def __init__(self, triangles: np.ndarray, neighbours: np.ndarray, corners: _Corners) -> None:
        self.triangles = triangles
        self.neighbours = neighbours
        self.incident = corners.incident

    def ring(self, v: int) -> Tuple[List[int], bool]:
        """Triangles round ``v`` counter-clockwise, and whether they close a full turn."""
        incident = self.incident(v)
        tri, nbr = self.triangles, self.neighbours

        def step(t: int, forward: bool) -> int:
            corners = tri[t]
            k = 0 if corners[0] == v else (1 if corners[1] == v else 2)
            return int(nbr[t, (k + 1) % 3] if forward else nbr[t, (k + 2) % 3])

        start = int(incident[0])
        t = start
        while True:  # walk clockwise to an open end, if any
            back = step(t, forward=False)
            if back < 0 or back == start:
                break
            t = back
        closed = back == start
        first = start if closed else t
        ring = [first]
        t = step(first, forward=True)
        while t >= 0 and t != first and len(ring) <= incident.size:
            ring.append(t)
            t = step(t, forward=True)
        return ring, closed


def _runs(flags: np.ndarray, closed: bool) -> Tuple[List[List[int]], List[List[int]]]:
    """``(fans, gaps)`` round a node: runs of kept positions, and runs of removed positions lying
    between two fans (on an open star, removed runs at its two ends face the outside)."""
    count = flags.size
    if closed:
        if flags.all() or not flags.any():
            return ([list(range(count))] if flags.all() else []), []
        start = int(np.flatnonzero(flags)[0])
        order = [(start + i) % count for i in range(count)]
    else:
        order = list(range(count))
    fans: List[List[int]] = []
    gaps: List[List[int]] = []
    current: List[int] = []
    current_kept = None
    for i in order:
        kept = bool(flags[i])
        if kept != current_kept and current:
            (fans if current_kept else gaps).append(current)
            current = []
        current.append(i)
        current_kept = kept
    if current:
        (fans if current_kept else gaps).append(current)
    if not closed and gaps:
        if not flags[order[0]]:
            gaps.pop(0)
        if gaps and not flags[order[-1]]:
            gaps.pop()
    return fans, gaps


def _repair(triangles: np.ndarray, neighbours: np.ndarray, keep: np.ndarray, score: np.ndarray,
            area: np.ndarray, corners: _Corners, rank: np.ndarray, progress: Progress,
            too_large: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """``(keep, isolated)``: give every node a triangle, then remove every bow-tie; ``isolated``
    are the nodes left without one, because each of their triangles is ``too_large`` (a repair
    would put a wedge over the land: better reported than meshed).

    At a bow-tie the fix that changes the least area wins: keep a gap of removed triangles, or
    drop a dangling fan of one or two triangles (when no node is left without a triangle). A
    triangle changes at most once in that pass. Whatever remains is then mended by keeping a gap
    with no triangle ``too_large`` in it, else by :func:`_last_resort`; a triangle is dropped at
    most once there, so the repair always ends. Nodes are handled in the order of ``rank`` (their
    place in the canonical spatial order), so the result does not depend on how the nodes are
    numbered.
    """
    n = corners.n
    star = _Star(triangles, neighbours, corners)
    count = np.bincount(triangles[keep].ravel(), minlength=n)
    present = np.bincount(triangles.ravel(), minlength=n) > 0
    fixed = np.zeros(keep.size, dtype=bool)  # set by the repair: never changed again
    orphans = np.flatnonzero(present & (count == 0))
    isolated = []
    for v in orphans[np.argsort(rank[orphans])]:
        if count[v] == 0:
            incident = star.incident(int(v))
            incident = incident[~too_large[incident]]
            if incident.size == 0:
                isolated.append(int(v))
                continue
            best = incident[np.argmin(score[incident])]
            keep[best] = fixed[best] = True
            count[triangles[best]] += 1
    queue = _NodeQueue(rank, _bow_tie_nodes(triangles, neighbours, keep, n))
    rounds = 0
    while queue:
        v = queue.pop()
        rounds += 1
        if rounds % 1000 == 0:
            progress.check()
        ring, closed = star.ring(v)
        ring = np.asarray(ring)
        fans, gaps = _runs(keep[ring], closed)
        if len(fans) <= 1 or not gaps:
            continue
        options = []
        for gap in gaps:
            chosen = ring[gap]
            if not fixed[chosen].any() and not too_large[chosen].any():
                options.append((float(area[chosen].sum()), 0, int(chosen.min()), "fill", chosen))
        for fan in fans:
            chosen = ring[fan]
            if chosen.size <= 2 and not fixed[chosen].any():
                nodes, lost = np.unique(triangles[chosen].ravel(), return_counts=True)
                if (count[nodes] > lost).all():
                    options.append((float(area[chosen].sum()), 1, int(chosen.min()), "drop", chosen))
        if not options:
            continue
        _, _, _, kind, chosen = min(options, key=lambda option: option[:3])
        keep[chosen] = kind == "fill"
        fixed[chosen] = True
        np.add.at(count, triangles[chosen].ravel(), 1 if kind == "fill" else -1)
        queue.push(v)
        queue.push_all(triangles[chosen].ravel())
    # What is left (every option already used once): keep a gap with no wedge over land in it,
    # else see _last_resort.
    allowance = np.full(keep.size, np.nan)
    queue = _NodeQueue(rank, _bow_tie_nodes(triangles, neighbours, keep, n))
    while queue:
        v = queue.pop()
        ring, closed = star.ring(v)
        ring = np.asarray(ring)
        fans, gaps = _runs(keep[ring], closed)
        if len(fans) <= 1 or not gaps:
            continue
        gaps = [ring[g] for g in gaps]
        clean = [g for g in gaps if not too_large[g].any() and np.isnan(allowance[g]).all()]
        if clean:
            chosen, fill = min(clean, key=lambda g: (g.size, float(score[g].max()), int(g.min()))), True
        else:
            chosen, fill, lonely = _last_resort(triangles, [ring[f] for f in fans], gaps, area, count, allowance)
            isolated.extend(lonely)
        keep[chosen] = fill
        np.add.at(count, triangles[chosen].ravel(), 1 if fill else -1)
        queue.push(v)
        queue.push_all(triangles[chosen].ravel())
    isolated = np.asarray(isolated, dtype=np.int64)
    return keep, isolated[np.bincount(triangles[keep].ravel(), minlength=n)[isolated] == 0]


def _last_resort(triangles: np.ndarray, fans: List[np.ndarray], gaps: List[np.ndarray], area: np.ndarray,
                 count: np.ndarray, allowance: np.ndarray) -> Tuple[np.ndarray, bool, List[int]]:
    """``(triangles, keep them?, nodes isolated)``: the mend of a bow-tie whose every gap holds a
    triangle too large for a repair or one dropped here before. ``fans``, ``gaps``: triangle
    indices; ``count (n,)``: kept triangles per node; ``allowance (m,)``: for a triangle dropped
    here, the area further drops may still cost (it was dropped to spare a wedge of that much
    more), NaN for the others; the chosen fan's is set.

    Keeping a gap costs its area, or for a gap that would undo a drop, that drop's allowance. The
    dangling fan of least area goes if it costs less than every gap (a fan never dropped before,
    so the repair ends), and leaves at most MAX_ISOLATED_BY_FAN nodes in no triangle."""
    costs = [float(area[g].sum()) if np.isnan(allowance[g]).all() else float(np.nanmax(allowance[g]))
             for g in gaps]
    limit = min(costs)
    options = []
    for fan in fans:
        if np.isnan(allowance[fan]).all():
            nodes, lost = np.unique(triangles[fan].ravel(), return_counts=True)
            lonely = nodes[count[nodes] == lost]
            options.append((lonely.size, float(area[fan].sum()), int(fan.min()), fan, lonely))
    if options:
        lonely_count, fan_area, _, fan, lonely = min(options, key=lambda option: option[:3])
        if fan_area < limit and lonely_count <= MAX_ISOLATED_BY_FAN:
            allowance[fan] = limit - fan_area
            return fan, False, [int(v) for v in lonely]
    return gaps[int(np.argmin(costs))], True, []


class _NodeQueue:
    """Nodes to look at, smallest ``rank`` first, each at most once at a time."""

    def __init__(self, rank: np.ndarray, nodes) -> None:
        self.rank = rank
        self.waiting: set = set()
        self.heap: List[Tuple[int, int]] = []
        self.push_all(nodes)

    def push(self, v) -> None:
        v = int(v)
        if v not in self.waiting:
            self.waiting.add(v)
            heapq.heappush(self.heap, (int(self.rank[v]), v))

    def push_all(self, nodes) -> None:
        for v in np.asarray(nodes).ravel():
            self.push(v)

    def pop(self) -> int:
        _, v = heapq.heappop(self.heap)
        self.waiting.discard(v)
        return v

    def __bool__(self) -> bool:
        return bool(self.heap)


def _crosses_void(xy: np.ndarray, triangles: np.ndarray, edges: np.ndarray, around: np.ndarray) -> np.ndarray:
    """``(k,) bool``: which ``triangles (k, 3)`` have a point of their longest edge (a quarter,
    half or three quarters along it) further than REPAIR_VOID times ``around (k,)`` from every
    node of ``xy``. ``edges (k, 3)``: the length of the edge opposite each corner. Along a survey
    line a sliver's long edge passes its soundings; across land it passes none."""
    if triangles.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    corner = np.argmax(edges, axis=1)
    ends = np.take_along_axis(triangles, (corner[:, None] + np.array([1, 2])) % 3, axis=1)
    a, b = xy[ends[:, 0]], xy[ends[:, 1]]
    tree = cKDTree(xy, balanced_tree=False, compact_nodes=False)  # built twice as fast
    gap = np.max([tree.query(a + f * (b - a))[0] for f in (0.25, 0.5, 0.75)], axis=0)
    return gap > REPAIR_VOID * around


def _refill_specks(neighbours: np.ndarray, keep: np.ndarray) -> None:
    """Keep again every lone removed triangle inside the water: one triangle is no island."""
    removed = np.flatnonzero(~keep)
    across = neighbours[removed]
    inside = (across >= 0).all(axis=1)
    surrounded = inside & keep[np.where(across >= 0, across, 0)].all(axis=1)
    keep[removed[surrounded]] = True


def _groups(flags: np.ndarray, neighbours: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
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


def _remove_from(front: np.ndarray, keep: np.ndarray, neighbours: np.ndarray, removable: np.ndarray,
                 levees: np.ndarray, progress: Progress) -> None:
    """Clear ``keep`` from the ``front`` triangles on, spreading to neighbours that are
    ``removable``, and along a levee strip (``levees``) but not out of it into the triangles
    beside it: those are judged from the outside, as everywhere (a strip across a floodplain has
    big water triangles on both sides)."""
    while front.any():
        keep[front] = False
        from_water = _reached(neighbours, front & ~levees)
        from_levee = _reached(neighbours, front & levees)
        front = keep & ((from_water & removable) | (from_levee & levees))
        progress.check()


def _touching(flags: np.ndarray, neighbours: np.ndarray, removed: np.ndarray) -> np.ndarray:
    """``flags`` restricted to the edge-connected groups with a triangle next to a ``removed``
    one or on the hull."""
    members, label = _groups(flags, neighbours)
    out = np.zeros_like(flags)
    if members.size:
        across = neighbours[members]
        beside = ((across < 0) | removed[np.where(across >= 0, across, 0)]).any(axis=1)
        touching = np.zeros(label.max() + 1, dtype=bool)
        touching[label[beside]] = True
        out[members[touching[label]]] = True
    return out


def _reached(neighbours: np.ndarray, flags: np.ndarray) -> np.ndarray:
    """``(m,) bool``: the triangles across an edge of a flagged one."""
    across_edges = neighbours[flags].ravel()
    out = np.zeros_like(flags)
    out[across_edges[across_edges >= 0]] = True
    return out


def _facing(neighbours: np.ndarray, rows: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """``(facing (r, 3), inside (r, 3) bool)``: the triangles across each edge of ``rows``, 0
    where the edge is on the outside (``inside`` False), so they index arrays directly."""
    facing = neighbours[rows]
    inside = facing >= 0
    return np.where(inside, facing, 0), inside


def _in_groups(flags: np.ndarray, neighbours: np.ndarray, least: int) -> np.ndarray:
    """``flags`` restricted to edge-connected groups of at least ``least`` triangles."""
    members, label = _groups(flags, neighbours)
    out = np.zeros_like(flags)
    if members.size:
        out[members[np.bincount(label)[label] >= least]] = True
    return out


def _refill_pockets(neighbours: np.ndarray, keep: np.ndarray, seeds: np.ndarray) -> None:
    """Keep again every enclosed group of removed triangles that holds no island seed or levee
    strip: a pocket of the outside that a bow-tie repair closed off, not an island."""
    removed, label = _groups(~keep, neighbours)
    if removed.size == 0:
        return
    groups = label.max() + 1
    outside = np.zeros(groups, dtype=bool)
    outside[label[(neighbours[removed] < 0).any(axis=1)]] = True
    seeded = np.zeros(groups, dtype=bool)
    seeded[label[seeds[removed]]] = True
    keep[removed[~outside[label] & ~seeded[label]]] = True


def _bow_tie_nodes(triangles: np.ndarray, neighbours: np.ndarray, keep: np.ndarray, n: int) -> np.ndarray:
    """Nodes with more than two boundary edges of the kept triangles."""
    degree = np.bincount(boundary_edges_of(triangles, neighbours, keep).ravel(), minlength=n)
    return np.flatnonzero(degree > 2)


def base_scale(distance: np.ndarray, element: np.ndarray) -> np.ndarray:
    """The spacing of a node off any survey track: its element size, or the distance to its
    fourth nearest node where that is larger (in an irregular scatter the smallest triangle round
    a node is much smaller than the spacing). ``distance (n, k)``: nearest-node distances."""
    return np.maximum(element, distance[:, min(DENSITY_NEIGHBOUR, distance.shape[1] - 1)])


def nearest_nodes(xy: np.ndarray, k: int = TRACK_NEIGHBOURS + 1, workers: int = -1) -> Tuple[np.ndarray, np.ndarray]:
    """``(distance (n, k), index (n, k))``: the ``k`` nearest nodes of each node of ``xy (n, 2)``,
    itself first. Ties among equal distances follow the order of ``xy``: give it the nodes in
    the canonical spatial order for a result that does not depend on the order of input rows.
    Needs only the positions, so the pipeline runs it beside the triangulation."""
    k = min(k, xy.shape[0])
    return cKDTree(xy).query(xy, k=k, workers=workers)


CHUNK = 1 << 16  # nodes per block of the per-node loops: small temporaries, reused memory


def _line_axes(xy: np.ndarray, near: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """``(angle, flatness)``, each ``(n,)``: the direction of the main axis of each node's
    ``near (n, k)`` nearest nodes (itself included: its zero offset adds nothing) and how flat
    they lie (minor over major variance; 0 on a straight track)."""
    n, k = near.shape
    x, y = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])
    angle, flatness = np.empty(n), np.empty(n)
    for lo in range(0, n, CHUNK):
        hi = min(lo + CHUNK, n)
        dx = x[near[lo:hi]] - x[lo:hi, None]
        dy = y[near[lo:hi]] - y[lo:hi, None]
        cxx = (dx * dx).sum(axis=1) / (k - 1)
        cyy = (dy * dy).sum(axis=1) / (k - 1)
        cxy = (dx * dy).sum(axis=1) / (k - 1)
        angle[lo:hi] = 0.5 * np.arctan2(2.0 * cxy, cxx - cyy)
        trace, det = cxx + cyy, cxx * cyy - cxy ** 2
        root = np.sqrt(np.maximum(trace ** 2 / 4 - det, 0))
        flatness[lo:hi] = (trace / 2 - root) / np.maximum(trace / 2 + root, 1e-300)
    return angle, flatness


def _off_line_edges(xy: np.ndarray, corners: _Corners, cos_axis: np.ndarray, sin_axis: np.ndarray,
                    along: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(across, next_track, next_node)``, each ``(n,)``: per node, its shortest edge more than
    LEVEE_OFF_ROW_SINE (and TRACK_OFF_LINE_SINE) off its own line, ignoring edges shorter than
    TRACK_NEAR_DUPLICATE of ``along`` (GPS noise along a track lies in any direction); inf
    where none; and the node at the far end of the second (-1 where none). Squared lengths and
    squared sines (cross product over length) spare a root per edge; the edges are taken in
    blocks of nodes."""
    x, y = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])
    across, next_track = np.full(corners.n, np.inf), np.full(corners.n, np.inf)
    next_node = np.full(corners.n, -1, dtype=np.int64)
    present, first = corners.present, corners.first
    ends = np.append(first[1:], corners.node.size)
    for lo in range(0, present.size, CHUNK):
        hi = min(lo + CHUNK, present.size)
        c0, c1 = int(first[lo]), int(ends[hi - 1])
        start, end = corners.node[c0:c1], corners.edge_end[c0:c1]
        vx = x[end] - x[start]
        vy = y[end] - y[start]
        length2 = vx * vx + vy * vy
        cross = vx * sin_axis[start] - vy * cos_axis[start]
        cross *= cross
        real = length2 >= (TRACK_NEAR_DUPLICATE * along[start]) ** 2
        off_row = real & (cross > LEVEE_OFF_ROW_SINE ** 2 * length2)
        offsets = first[lo:hi] - c0
        nodes = present[lo:hi]
        across[nodes] = np.minimum.reduceat(np.where(off_row, length2, np.inf), offsets)
        off_row &= cross > TRACK_OFF_LINE_SINE ** 2 * length2  # now off the line (a steeper angle)
        shortest = np.minimum.reduceat(np.where(off_row, length2, np.inf), offsets)
        next_track[nodes] = shortest
        at_shortest = off_row & (length2 == np.repeat(shortest, ends[lo:hi] - first[lo:hi]))
        next_node[nodes] = np.maximum.reduceat(np.where(at_shortest, end, -1), offsets)
    return np.sqrt(across), np.sqrt(next_track), next_node


def node_spacings(xy: np.ndarray, triangles: np.ndarray, longest: np.ndarray, radius: np.ndarray,
                  corners: Optional[_Corners] = None,
                  nearest: Optional[Tuple[np.ndarray, np.ndarray]] = None,
                  out: Optional[dict] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(element, across, spacing)``, each ``(n,)``: a node's element size, its distance to the
    nearest node off its own line, and the spacing its triangles are judged by. ``nearest``: the
    :func:`nearest_nodes` of ``xy`` when ``xy`` is in the canonical spatial order (else they
    are found here, on that order). ``out``: a dict to receive ``around (n,)``, the median
    spacing of each node's nearest nodes, and ``along (n,)``."""
    n = xy.shape[0]
    corners = corners if corners is not None else _Corners(triangles, n)
    well = np.where(radius <= WELL_SHAPED_RADIUS * longest, longest, np.inf)
    element = corners.per_node(well, np.minimum, np.inf)
    if not np.isfinite(element[corners.present]).all():
        element = np.where(np.isfinite(element), element, corners.per_node(longest, np.minimum, np.inf))

    # Each node's own line: the main axis of its nearest nodes.
    if nearest is None:
        order = spatial_order(xy)
        sorted_xy = xy[order]
        distance, near = nearest_nodes(sorted_xy)
    else:
        order, sorted_xy = np.arange(n), xy
        distance, near = nearest
    angle, flatness = np.empty(n), np.empty(n)
    angle[order], flatness[order] = _line_axes(sorted_xy, near)
    cos_axis, sin_axis = np.cos(angle), np.sin(angle)
    along = np.empty(n)
    along[order] = distance[:, min(2, distance.shape[1] - 1)]  # the second nearest: one near-duplicate is ignored
    across, next_track, next_node = _off_line_edges(xy, corners, cos_axis, sin_axis, along)
    across = np.where(np.isfinite(across), across, element)
    exposed = np.isfinite(next_track)
    next_track = np.where(exposed, next_track, element)
    # Only on a survey track, where the next track is much further than the soundings are
    # apart, does the next track set the spacing; tracks further apart than TRACK_MAX_ANISOTROPY times
    # their sounding spacing are separate tracks, not a survey of the water between them. Land
    # has no nodes, so a shore node's nearest nodes are all in the water.
    density = np.empty(n)
    density[order] = base_scale(distance, element[order])
    on_track = (flatness < TRACK_FLATNESS) & (next_track > TRACK_MIN_ANISOTROPY * density)
    spacing = np.where(on_track, np.minimum(next_track, TRACK_MAX_ANISOTROPY * along), density)
    _lend_track_spacing(spacing, flatness, exposed, on_track, next_node, along, order, near)
    # A node at the head of a narrow inlet or cove has no small well-shaped triangle: its element
    # is one spanning the land. Its nearest nodes (along the shore, on both sides) know better:
    # a spacing is never more than SPACING_CAP times theirs. At the end of a lone track most of
    # them can be such nodes; once capped, the largest of theirs is a guard there too, for a
    # spacing out of all proportion to the nodes round it (a track's next one, however noisy
    # the soundings along it, is under TRACK_MAX_ANISOTROPY times their reach).
    around = np.empty(n)
    around[order] = _median_of_others(spacing, order, near)
    spacing = np.minimum(spacing, SPACING_CAP * around)
    if near.shape[1] > 1:  # only a node over SPACING_CAP times its nearest one's can be over their largest
        rows = np.flatnonzero((spacing[order] > SPACING_CAP * spacing[order[near[:, 1]]])
                              & (spacing[order] > TRACK_MAX_ANISOTROPY * distance[:, -1]))
        others = order[near[rows, 1:]]
        spacing[order[rows]] = np.minimum(spacing[order[rows]], SPACING_CAP * spacing[others].max(axis=1))
    if out is not None:
        around[order] = _median_of_others(spacing, order, near)
        out["around"] = around
        out["along"] = along
    return element, across, spacing


def _lend_track_spacing(spacing: np.ndarray, flatness: np.ndarray, exposed: np.ndarray, on_track: np.ndarray,
                        next_node: np.ndarray, along: np.ndarray, order: np.ndarray, near: np.ndarray) -> None:
    """In place on ``spacing (n,)``: a sounding hidden in its track's noise (on a line, with no
    Delaunay edge off it) takes the median spacing of the track soundings among its nearest
    whose edge to the next track ends on a line too (a track faces a track; a creek's bank
    faces the land's far shore), at most TRACK_MAX_ANISOTROPY times its sounding spacing."""
    on_line = flatness < TRACK_FLATNESS
    lender = on_track & exposed & (next_node >= 0) & on_line[np.maximum(next_node, 0)]
    rows = np.flatnonzero((on_line & ~exposed)[order])
    if rows.size == 0 or near.shape[1] < 2 or not lender.any():
        return
    others = order[near[rows, 1:]]
    lent = np.where(lender[others], spacing[others], np.nan)
    has = np.isfinite(lent).any(axis=1)
    rows, lent = rows[has], lent[has]
    count = np.isfinite(lent).sum(axis=1)
    lent = np.sort(np.where(np.isfinite(lent), lent, np.inf), axis=1)
    median = lent[np.arange(lent.shape[0]), count // 2]  # the upper median of the finite ones
    nodes = order[rows]
    spacing[nodes] = np.maximum(spacing[nodes], np.minimum(median, TRACK_MAX_ANISOTROPY * along[nodes]))


def _median_of_others(values: np.ndarray, order: np.ndarray, near: np.ndarray) -> np.ndarray:
    """``(n,)`` in the order of ``near (n, k)`` (rows: nodes ``order``, columns: their nearest
    nodes, themselves first, as positions in ``order``): the median of ``values`` over each
    node's other nearest nodes (the upper one of an even count), in blocks of nodes."""
    k = near.shape[1] - 1
    if k < 1:
        return values[order].copy()
    out = np.empty(near.shape[0])
    for lo in range(0, near.shape[0], CHUNK):
        block = values[order[near[lo:lo + CHUNK, 1:]]]
        out[lo:lo + CHUNK] = np.partition(block, k // 2, axis=1)[:, k // 2]
    return out


def too_big(radius: np.ndarray, longest: np.ndarray, coarsest: np.ndarray, tightness: float) -> np.ndarray:
    """Rule 2, ``(m,) bool``: triangles too big for their place. ``radius``, ``longest`` and
    ``coarsest`` (the spacing of the coarsest corner) are ``(m,)``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return (radius / coarsest > TOO_BIG_RADIUS * tightness) | (longest / coarsest > TOO_BIG_EDGE * tightness)


def island_seeds(longest: np.ndarray, coarsest: np.ndarray, neighbours: np.ndarray, tightness: float) -> np.ndarray:
    """Rule 4, ``(m,) bool``: triangles that start an island: long for their place, in groups of
    at least ISLAND_SEED_TRIANGLES (one alone is a quirk of the scatter)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        long = longest / coarsest > ISLAND_EDGE * tightness
    return _in_groups(long, neighbours, ISLAND_SEED_TRIANGLES)


def quiet_islands(xy: np.ndarray, triangles: np.ndarray, neighbours: np.ndarray, candidates: np.ndarray,
                  radius: np.ndarray, spacing: np.ndarray, along: np.ndarray, tightness: float = 1.0) -> np.ndarray:
    """Rule 4b, ``(m,) bool``: the groups of ``candidates`` (too-big triangles the carving kept,
    ``(m,)``) that are islands of a regular scatter (a model mesh, a gridded survey). A group's
    largest empty disk (``radius``: circumradii ``(m,)``) is wider than QUIET_ISLAND_RADIUS
    (times ``tightness``) the mean spacing of the nodes just round it (its own nodes have
    larger spacings, their nearest nodes being further away); its nodes are alike (spacings
    within QUIET_SPREAD: not a change of spacing); and the nodes within QUIET_RADIUS of their
    mean spacing round it are a regular scatter: at most half on survey tracks (``along (n,)``,
    the second-nearest distance, under QUIET_NEAREST of the spacing) and under QUIET_RATE on
    another such triangle (a random scatter's voids look like islands everywhere)."""
    out = np.zeros(triangles.shape[0], dtype=bool)
    members, label = _groups(candidates, neighbours)
    if members.size == 0:
        return out
    order = np.argsort(label, kind="stable")
    members, label = members[order], label[order].astype(np.int64)
    size = np.bincount(label)
    starts = np.concatenate([[0], np.cumsum(size)[:-1]])
    corners = triangles[members]
    widest = np.maximum.reduceat(radius[members], starts)
    lowest = np.minimum.reduceat(spacing[corners].min(axis=1), starts)
    highest = np.maximum.reduceat(spacing[corners].max(axis=1), starts)
    # The nodes just round the group: the third corners of the triangles beside it.
    beside, inside = _facing(neighbours, members)
    group_of = np.full(triangles.shape[0], -1)
    group_of[members] = label
    outer = inside & (group_of[beside] != label[:, None])
    third = triangles[beside].sum(axis=2) - (corners.sum(axis=1)[:, None] - corners)
    outer_group = np.broadcast_to(label[:, None], outer.shape)[outer]
    with np.errstate(divide="ignore", invalid="ignore"):
        typical = np.bincount(outer_group, weights=spacing[third[outer]], minlength=size.size) / \
            np.bincount(outer_group, minlength=size.size)
        chosen = np.flatnonzero((size >= ISLAND_SEED_TRIANGLES) & (highest < QUIET_SPREAD * lowest)
                                & (widest > QUIET_ISLAND_RADIUS * tightness * typical))
    if chosen.size == 0:
        return out
    # Each chosen group's nodes, once: its centre, reach and node count.
    pick = np.isin(label, chosen)
    node_group, node = _group_nodes(label[pick], corners[pick], xy.shape[0])
    own = np.bincount(node_group, minlength=size.size)[chosen].astype(np.float64)
    centre = np.column_stack([np.bincount(node_group, weights=xy[node, k], minlength=size.size)[chosen]
                              for k in (0, 1)]) / own[:, None]
    farthest = np.zeros(size.size)
    np.maximum.at(farthest, node_group, np.hypot(*(xy[node] - centre[np.searchsorted(chosen, node_group)]).T))
    reach = farthest[chosen] + QUIET_RADIUS * np.bincount(node_group, weights=spacing[node],
                                                          minlength=size.size)[chosen] / own
    on_big = np.zeros(xy.shape[0], dtype=bool)
    on_big[corners.ravel()] = True
    with np.errstate(divide="ignore", invalid="ignore"):
        track = ~(along / spacing > QUIET_NEAREST)  # no spacing counts as a track node

    def within(flags: np.ndarray) -> np.ndarray:
        if not flags.any():
            return np.zeros(chosen.size)
        tree = cKDTree(xy[flags], balanced_tree=False, compact_nodes=False)  # built twice as fast
        return np.asarray(tree.query_ball_point(centre, reach, return_length=True), dtype=np.float64)

    total, big_nodes, track_nodes = within(np.ones(xy.shape[0], dtype=bool)), within(on_big), within(track)
    rate = (big_nodes - own) / np.maximum(total - own, 1.0)
    island = np.zeros(size.size, dtype=bool)
    island[chosen[(2 * track_nodes < total) & (rate < QUIET_RATE)]] = True
    out[members[island[label]]] = True
    return out


def thin_triangles(triangles: np.ndarray, height: np.ndarray, element: np.ndarray,
                   across: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """``(strip, thin)``, each ``(m,) bool``, the shapes rule 3 looks for. ``thin``: ``height``
    over the longest edge under LEVEE_CHAIN_THINNESS of the corners' median ``element`` size
    (a cap of a chain may be); ``strip``: under LEVEE_THINNESS, with every corner's other bank
    (``across``, ``(n,)``) closer than LEVEE_BANK_DISTANCE of its ``element`` size."""
    a, b, c = element[triangles[:, 0]], element[triangles[:, 1]], element[triangles[:, 2]]
    middle = np.maximum(np.minimum(a, b), np.minimum(np.maximum(a, b), c))  # the median of three, exactly, without a sort
    with np.errstate(divide="ignore", invalid="ignore"):
        thinness = height / middle
        banks_close = (across / element)[triangles].max(axis=1) < LEVEE_BANK_DISTANCE
    return (thinness < LEVEE_THINNESS) & banks_close, thinness < LEVEE_CHAIN_THINNESS


def levee_strips(strip: np.ndarray, thin: np.ndarray, neighbours: np.ndarray, edges: np.ndarray,
                 big: np.ndarray) -> np.ndarray:
    """Rule 3, ``(m,) bool``: the triangles of levee strips. A triangle is a ``strip`` one (thin
    for its place between close banks, :func:`thin_triangles`) or a cap in a chain of ``thin``
    ones (:func:`_cap_chains`); it counts in strips of at least LEVEE_STRIP_TRIANGLES (a lone
    thin triangle between two close nodes is common in any scatter and means nothing). ``edges
    (m, 3)``: the length of the edge opposite each corner, as ``neighbours`` is ordered; ``big
    (m,) bool``: the triangles a bank facing them does not face water by: too big for their
    place (rule 2), or, on the second look after the carving, those too big that it removed."""
    chains = _cap_chains(thin, neighbours, edges, big)
    for _ in range(LEVEE_CHAIN_GAP):  # a thin triangle between a link of a chain and a strip is a link
        near = _reached(neighbours, chains) & thin & ~chains
        if not near.any():
            break
        candidates = np.flatnonzero(near)
        facing, inside = _facing(neighbours, candidates)
        links = inside & (chains[facing] | strip[facing])
        chains[candidates[links.sum(axis=1) >= 2]] = True
    return _in_groups(strip | chains, neighbours, LEVEE_STRIP_TRIANGLES)


def _group_nodes(label: np.ndarray, corners: np.ndarray, n: int) -> Tuple[np.ndarray, np.ndarray]:
    """``(group, node)``, each ``(p,)``: every pair of a group ``label (r,)`` and a node of its
    triangles ``corners (r, 3)`` (of ``n`` nodes) once, sorted by group."""
    pair = np.unique(np.repeat(label.astype(np.int64), 3) * n + corners.ravel())
    return pair // n, pair % n


def _stranded(removed: np.ndarray, triangles: np.ndarray, keep: np.ndarray, neighbours: np.ndarray,
              n: int) -> np.ndarray:
    """``(m,) bool``: the groups of ``removed`` levee triangles (edge-connected) more than
    LEVEE_STRANDED of whose nodes (of ``n``) are in no ``keep`` triangle."""
    out = np.zeros(keep.size, dtype=bool)
    members, label = _groups(removed, neighbours)
    if members.size == 0:
        return out
    count = np.bincount(triangles[keep].ravel(), minlength=n)
    group, node = _group_nodes(label, triangles[members], n)
    groups = int(label.max()) + 1
    stranded = np.bincount(group, weights=count[node] == 0, minlength=groups)
    out[members[(stranded > LEVEE_STRANDED * np.bincount(group, minlength=groups))[label]]] = True
    return out


def _cap_chains(thin: np.ndarray, neighbours: np.ndarray, edges: np.ndarray, big: np.ndarray) -> np.ndarray:
    """``(m,) bool``: ``thin`` triangles with exactly one bank edge (at least LEVEE_BANK_EDGE of
    their longest) facing water (a triangle neither thin nor ``big``), whose two other edges
    both face such caps: the triangles between two rows of nodes closer together than their
    spacing along the rows, with water on both sides. A creek narrower than an element has the
    same caps but land (big triangles) beyond its banks, and needles between survey tracks
    have their long edges on needles. The outside of the triangulation is no bank (the
    carving starts there anyway)."""
    thin_ones = np.flatnonzero(thin)  # the only candidates, a fraction of all
    facing, inside = _facing(neighbours, thin_ones)
    length = edges[thin_ones]
    bank = (length >= LEVEE_BANK_EDGE * length.max(axis=1, keepdims=True)) & inside & ~(thin | big)[facing]
    cap = np.zeros_like(thin)
    cap[thin_ones] = bank.sum(axis=1) == 1
    chained = cap[thin_ones] & ((~bank & inside & cap[facing]).sum(axis=1) == 2)
    out = np.zeros_like(thin)
    out[thin_ones[chained]] = True
    return out


def carve(xy: np.ndarray, triangles: np.ndarray, *, tightness: float = 1.0,
          progress: Optional[Progress] = None, neighbours: Optional[np.ndarray] = None,
          nearest: Optional[Tuple[np.ndarray, np.ndarray]] = None, details: Optional[dict] = None) -> np.ndarray:
    """``(m,) bool``: which of the Delaunay ``triangles (m, 3)`` over ``xy (n, 2)`` are water.
    ``nearest``: the :func:`nearest_nodes` of ``xy``, given when ``xy`` is in the canonical
    spatial order (the pipeline's), else found here. ``details``: a dict to receive, for the
    benchmarks, ``spacing (n,)``, ``carved (m,) bool`` (before the repairs) and ``repaired
    (m,) bool`` (the triangles the repairs kept again), and ``isolated (i,)``: the nodes left in
    no triangle because each of theirs would be a wedge over land.

    Every node of ``triangles`` is in a kept triangle (but the isolated ones), and no node is a
    bow-tie.
    """
    if not (0.2 <= float(tightness) <= 5.0):
        raise ValueError(f"tightness must be between 0.2 and 5 (1 is the default), not {tightness!r}")
    progress = as_progress(progress)
    n = xy.shape[0]
    if neighbours is None:
        neighbours = triangle_neighbours(triangles)
    corners = _Corners(triangles, n)
    found = {}
    longest, radius, height = triangle_shape(xy, triangles, out=found)
    element, across, spacing = node_spacings(xy, triangles, longest, radius, corners, nearest, out=found)
    progress.report(0.3)
    # Size is judged against the coarsest of the three nodes, so that an abrupt change of
    # spacing (a fine channel survey in a coarse model) does not look like land.
    coarsest = spacing[triangles].max(axis=1)
    islands = island_seeds(longest, coarsest, neighbours, tightness)
    big = too_big(radius, longest, coarsest, tightness)
    edges = found.pop("edges")
    strip, thin = thin_triangles(triangles, height, element, across)
    levees = levee_strips(strip, thin, neighbours, edges, big)
    removable = big | levees
    on_hull = (neighbours < 0).any(axis=1)
    front = removable & (on_hull | islands | levees)
    keep = np.ones(triangles.shape[0], dtype=bool)
    _remove_from(front, keep, neighbours, removable, levees, progress)
    # A second look at the levees, now that the carving has said which triangles are water: a
    # bank that faces a triangle too big for its place which the carving kept (water on both
    # sides of a levee, where a random scatter leaves a gap along the bank) faces water. Beyond a
    # creek's banks the land was carved away, so a creek is still no levee. Only strips that
    # touch what was removed (a levee's end, or the part the first look found): the voids of a
    # random scatter also make such chains here and there, and would become holes.
    second = levee_strips(strip, thin, neighbours, edges, big & ~keep) & keep & ~levees
    second = _touching(second, neighbours, ~keep)
    if second.any():
        levees = levees | second
        _remove_from(second, keep, neighbours, removable, levees, progress)
    quiet = quiet_islands(xy, triangles, neighbours, big & keep, radius, spacing, found["along"], tightness)
    if quiet.any():
        _remove_from(quiet, keep, neighbours, removable, levees, progress)
    keep |= _stranded(levees & ~keep, triangles, keep, neighbours, n) & ~big
    progress.report(0.7)
    _refill_specks(neighbours, keep)
    carved = keep.copy()
    rank = np.empty(n, dtype=np.int64)
    rank[np.arange(n) if nearest is not None else spatial_order(xy)] = np.arange(n)
    with np.errstate(divide="ignore", invalid="ignore"):
        long_size = longest / coarsest
    # A repair keeps no triangle much larger than the spacing round its nodes (a wedge over land):
    # larger by its size as an element (the side of the equilateral triangle of its area), so a
    # sliver along a survey line, which covers nothing, is not one. Nor does it keep a long
    # triangle whose longest edge crosses a void in the nodes (a sliver from the ends of survey
    # lines across a cape to a track beyond it).
    size = np.sqrt(2.0 * height * longest / np.sqrt(3.0))
    around = found["around"][triangles].max(axis=1)
    too_large = size > REPAIR_MAX * around
    long = np.flatnonzero(~keep & ~too_large & (longest > REPAIR_MAX * around))
    too_large[long[_crosses_void(xy, triangles[long], edges[long], around[long])]] = True
    # At a bend or fork of a long levee strip the repair would mend a bow-tie by keeping the
    # strip again (thin triangles, little area) rather than drop the triangle at the elbow.
    area = 0.5 * height * longest
    area[_in_groups(levees, neighbours, LEVEE_LONG_STRIP)] *= LEVEE_REPAIR_WEIGHT
    keep, isolated = _repair(triangles, neighbours, keep, long_size, area, corners, rank, progress, too_large)
    _refill_pockets(neighbours, keep, islands | levees | quiet)
    if details is not None:
        details.update(spacing=spacing, carved=carved, repaired=keep & ~carved, isolated=isolated)
    progress.report(1.0)
    return keep
