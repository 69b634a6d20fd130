"""Rule 5 of the adaptive boundary: the repairs that give every node a triangle and mend every
bow-tie node (two parts of the mesh touching at one point, which solvers reject), without
putting a wedge over land.

A node left in no triangle gets back its best-shaped one, but never one too large for a repair
(:func:`too_large_for_repair`); a node that only such a wedge would mesh is left isolated, and
reported. A bow-tie is mended by the change of least area: keeping a gap (a run of removed
triangles between two kept fans round the node), or dropping a dangling fan of one or two. The
bow-ties left are mended by keeping their smallest gap where it holds no triangle too large,
else by :func:`_last_resort`. Nodes are handled in the order of their spatial rank, so the
result does not depend on how the nodes are numbered.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import List, Tuple

import numpy as np

from ...progress import Progress
from ...rows import row_all, row_max
from ...topology import boundary_edges_of
from .context import CarveContext
from .groups import groups, in_groups


@dataclass(frozen=True)
class RepairThresholds:
    """Ratios unless a field says otherwise (docs/tuning-log.md, "Repairs")."""

    max_size: float = 3.0
    """Element size (the side of the equilateral triangle of its area) / the spacing round its
    nodes above which a repair never keeps a triangle: a wedge over land. Before it the repairs
    kept 7 and 3 such elements on two of the robustness surveys."""
    void: float = 0.75
    """Of that spacing: a point of a repair's long edge this far from every node is over land
    (in water every point is nearer a node than that, as the circumradius of a well-shaped
    element is). It took the survey lines at 15 degrees, 60 m apart from a web of 0.0018 to
    0.0001; testing the edge's middle only left 0.0018."""
    max_isolated_by_fan: int = 2
    """(count) Nodes a bow-tie repair may leave isolated rather than keep a wedge over land: on
    the Coos Bay survey such a fan is a track's last sliver or two, with a sounding or two."""
    long_strip: int = 32
    """(count) Triangles of a levee strip this long are no scatter quirk (the strips of 200,000
    random nodes have 15 at most)."""
    long_strip_weight: float = 10.0
    """A long strip's triangles count this times their area when a bow-tie repair chooses, so
    that at a bend the elbow goes rather than the strip coming back: Mississippi web 0.0013 ->
    0.0009, bridges 103 -> 56. Weighting every levee triangle opened holes in random nodes."""


def refill_specks(context: CarveContext, keep: np.ndarray) -> None:
    """Keep again every lone removed triangle inside the water: one triangle is no island."""
    removed = np.flatnonzero(~keep)
    across = context.neighbours[removed]
    inside = row_all(across >= 0)
    surrounded = inside & row_all(keep[np.where(across >= 0, across, 0)])
    keep[removed[surrounded]] = True


def too_large_for_repair(context: CarveContext, thresholds: RepairThresholds, keep: np.ndarray) -> np.ndarray:
    """``(m,) bool``: the triangles no repair keeps: larger, as an element, than ``max_size``
    times the spacing round their nodes (a sliver along a survey line covers nothing, and is
    not), or removed, longer than that and with a point of their longest edge further than
    ``void`` of that spacing from every node (a sliver from the ends of survey lines across a
    cape to a track beyond it: small in area, but it spans the land)."""
    shapes, triangles = context.shapes, context.triangles
    size = np.sqrt(2.0 * shapes.height * shapes.longest / np.sqrt(3.0))
    around = row_max(context.spacing.around[triangles])
    too_large = size > thresholds.max_size * around
    long = np.flatnonzero(~keep & ~too_large & (shapes.longest > thresholds.max_size * around))
    too_large[long[_crosses_void(context, thresholds, long, around[long])]] = True
    return too_large


def _crosses_void(context: CarveContext, thresholds: RepairThresholds, rows: np.ndarray,
                  around: np.ndarray) -> np.ndarray:
    """``(k,) bool``: which triangles ``rows`` have a point of their longest edge (a quarter,
    half or three quarters along it) further than ``void`` times ``around (k,)`` from every
    node. Along a survey line a sliver's long edge passes its soundings; across land it passes
    none."""
    if rows.size == 0:
        return np.zeros(0, dtype=bool)
    xy, triangles = context.xy, context.triangles[rows]
    corner = np.argmax(context.shapes.edges[rows], axis=1)
    ends = np.take_along_axis(triangles, (corner[:, None] + np.array([1, 2])) % 3, axis=1)
    a, b = xy[ends[:, 0]], xy[ends[:, 1]]
    gap = np.max([context.tree.query(a + f * (b - a), workers=-1)[0] for f in (0.25, 0.5, 0.75)], axis=0)
    return gap > thresholds.void * around


def repair(context: CarveContext, thresholds: RepairThresholds, keep: np.ndarray, levees: np.ndarray,
           seeds: np.ndarray, progress: Progress) -> Tuple[np.ndarray, np.ndarray]:
    """``(keep, isolated)``: ``keep`` repaired (every node in a triangle but the ``isolated``
    ones, no bow-tie), then every pocket of removed triangles the repair closed off that holds
    none of the ``seeds`` (island seeds, levee strips, quiet islands) kept again."""
    shapes = context.shapes
    too_large = too_large_for_repair(context, thresholds, keep)
    with np.errstate(divide="ignore", invalid="ignore"):
        score = shapes.longest / context.coarsest
    area = shapes.area
    area[in_groups(levees, context.neighbours, thresholds.long_strip)] *= thresholds.long_strip_weight
    keep, isolated = _repair(context, thresholds, keep, score, area, too_large, progress)
    _refill_pockets(context, keep, seeds)
    return keep, isolated


class _Star:
    """Triangles round each node, for the repairs: incidence lists and rotation via neighbours."""

    def __init__(self, context: CarveContext) -> None:
        self.triangles = context.triangles
        self.neighbours = context.neighbours
        self.incident = context.corners.incident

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


def _repair(context: CarveContext, thresholds: RepairThresholds, keep: np.ndarray, score: np.ndarray,
            area: np.ndarray, too_large: np.ndarray, progress: Progress) -> Tuple[np.ndarray, np.ndarray]:
    """``(keep, isolated)``: give every node a triangle, then remove every bow-tie (see the
    module's docstring). A triangle changes at most once in the first pass, and is dropped at
    most once in the second, so the repair always ends."""
    triangles, rank, n = context.triangles, context.rank, context.n
    star = _Star(context)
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
    queue = _NodeQueue(rank, _bow_tie_nodes(context, keep))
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
    queue = _NodeQueue(rank, _bow_tie_nodes(context, keep))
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
            chosen, fill, lonely = _last_resort(triangles, [ring[f] for f in fans], gaps, area, count, allowance,
                                                thresholds.max_isolated_by_fan)
            isolated.extend(lonely)
        keep[chosen] = fill
        np.add.at(count, triangles[chosen].ravel(), 1 if fill else -1)
        queue.push(v)
        queue.push_all(triangles[chosen].ravel())
    isolated = np.asarray(isolated, dtype=np.int64)
    return keep, isolated[np.bincount(triangles[keep].ravel(), minlength=n)[isolated] == 0]


def _last_resort(triangles: np.ndarray, fans: List[np.ndarray], gaps: List[np.ndarray], area: np.ndarray,
                 count: np.ndarray, allowance: np.ndarray, max_isolated: int) -> Tuple[np.ndarray, bool, List[int]]:
    """``(triangles, keep them?, nodes isolated)``: the mend of a bow-tie whose every gap holds a
    triangle too large for a repair or one dropped here before. ``fans``, ``gaps``: triangle
    indices; ``count (n,)``: kept triangles per node; ``allowance (m,)``: for a triangle dropped
    here, the area further drops may still cost (it was dropped to spare a wedge of that much
    more), NaN for the others; the chosen fan's is set.

    Keeping a gap costs its area, or for a gap that would undo a drop, that drop's allowance. The
    dangling fan of least area goes if it costs less than every gap (a fan never dropped before,
    so the repair ends), and leaves at most ``max_isolated`` nodes in no triangle."""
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
        if fan_area < limit and lonely_count <= max_isolated:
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


def _bow_tie_nodes(context: CarveContext, keep: np.ndarray) -> np.ndarray:
    """Nodes with more than two boundary edges of the kept triangles."""
    edges = boundary_edges_of(context.triangles, context.neighbours, keep)
    return np.flatnonzero(np.bincount(edges.ravel(), minlength=context.n) > 2)


def _refill_pockets(context: CarveContext, keep: np.ndarray, seeds: np.ndarray) -> None:
    """Keep again every enclosed group of removed triangles that holds no ``seeds``: a pocket of
    the outside that a bow-tie repair closed off, not an island."""
    neighbours = context.neighbours
    removed, label = groups(~keep, neighbours)
    if removed.size == 0:
        return
    group_count = label.max() + 1
    outside = np.zeros(group_count, dtype=bool)
    outside[label[(neighbours[removed] < 0).any(axis=1)]] = True
    seeded = np.zeros(group_count, dtype=bool)
    seeded[label[seeds[removed]]] = True
    keep[removed[~outside[label] & ~seeded[label]]] = True
