"""Rule 4 of the adaptive boundary: islands.

Island seeds are groups of triangles long for their place, where the carving starts inside the
water. After the carving, the islands of a regular scatter (a model mesh, a gridded survey) are
found once more: there every water triangle is near its spacing, so an island three elements
wide stands out although its fill triangles are too short to seed an island.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree

from ...rows import row_max, row_min, row_sum
from ...topology import stable_order
from .context import CarveContext
from .groups import facing, group_nodes, groups, in_groups


@dataclass(frozen=True)
class IslandThresholds:
    """``seed_edge`` and ``quiet_radius`` are scaled by ``tightness``; ratios unless a field says
    otherwise (docs/tuning-log.md, "Islands")."""

    seed_edge: float = 2.5
    """Longest edge / coarsest corner spacing of a triangle that can seed an island. At 2, holes
    open in a uniform random set (5.7% of it missed)."""
    seed_triangles: int = 3
    """(count) Such triangles side by side that make an island; one alone is a quirk."""
    quiet_radius: float = 1.15
    """Largest circumradius / mean spacing just round a group above which it is an island of a
    regular scatter. A node missing from a regular grid leaves 1.0-1.05, two missing 1.19;
    islands three elements wide give 1.25-1.37."""
    quiet_spread: float = 2.25
    """Largest / smallest spacing of the group's nodes above which it is a change of spacing,
    not an island (at the harbour's inlet mouth a fan of big triangles joins 18 and 54 m)."""
    quiet_reach: float = 8.0
    """Mean spacings of its nodes beyond the group: the neighbourhood that must be regular."""
    quiet_nearest: float = 0.72
    """Second-nearest distance / spacing under which a node is on a survey track; at most half
    of the neighbourhood may be (without this, 14 holes opened between the Coos Bay survey's
    tracks)."""
    quiet_rate: float = 0.3
    """Share of the neighbourhood's nodes on other such triangles under which it is regular: a
    random scatter has 0.39 or more, the neighbourhoods of the benchmarks' islands 0.21 at
    most."""

    def tightened(self, tightness: float) -> IslandThresholds:
        return replace(self, seed_edge=self.seed_edge * tightness, quiet_radius=self.quiet_radius * tightness)


def island_seeds(context: CarveContext, thresholds: IslandThresholds) -> np.ndarray:
    """``(m,) bool``: triangles that start an island: long for their place, in groups of at
    least ``seed_triangles``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        long = context.shapes.longest / context.coarsest > thresholds.seed_edge
    return in_groups(long, context.neighbours, thresholds.seed_triangles)


def quiet_islands(context: CarveContext, thresholds: IslandThresholds, candidates: np.ndarray) -> np.ndarray:
    """``(m,) bool``: the groups of ``candidates`` (too-big triangles the carving kept) that are
    islands of a regular scatter. A group's largest empty disk is wider than ``quiet_radius``
    times the mean spacing of the nodes just round it (its own nodes have larger spacings, their
    nearest nodes being further away); its nodes are alike (spacings within ``quiet_spread``: not
    a change of spacing); and the nodes within ``quiet_reach`` of their mean spacing round it are
    a regular scatter: at most half on survey tracks and under ``quiet_rate`` on another such
    triangle (a random scatter's voids look like islands everywhere)."""
    th = thresholds
    xy, triangles, neighbours = context.xy, context.triangles, context.neighbours
    radius, spacing, along = context.shapes.radius, context.spacing.spacing, context.spacing.along
    out = np.zeros(triangles.shape[0], dtype=bool)
    members, label = groups(candidates, neighbours)
    if members.size == 0:
        return out
    order = stable_order(label, int(label.max()) + 1)
    members, label = members[order], label[order].astype(np.int64)
    size = np.bincount(label)
    starts = np.concatenate([[0], np.cumsum(size)[:-1]])
    corners = triangles[members]
    widest = np.maximum.reduceat(radius[members], starts)
    lowest = np.minimum.reduceat(row_min(spacing[corners]), starts)
    highest = np.maximum.reduceat(row_max(spacing[corners]), starts)
    # The nodes just round the group: the third corners of the triangles beside it.
    beside, inside = facing(neighbours, members)
    group_of = np.full(triangles.shape[0], -1)
    group_of[members] = label
    outer = inside & (group_of[beside] != label[:, None])
    # The corner of the triangle beside, across each edge: its three corners' sum less the edge's two.
    third = row_sum(triangles[beside.ravel()]).reshape(beside.shape) - (row_sum(corners)[:, None] - corners)
    outer_group = np.broadcast_to(label[:, None], outer.shape)[outer]
    with np.errstate(divide="ignore", invalid="ignore"):
        typical = np.bincount(outer_group, weights=spacing[third[outer]], minlength=size.size) / \
            np.bincount(outer_group, minlength=size.size)
        chosen = np.flatnonzero((size >= th.seed_triangles) & (highest < th.quiet_spread * lowest)
                                & (widest > th.quiet_radius * typical))
    if chosen.size == 0:
        return out
    # Each chosen group's nodes, once: its centre, reach and node count.
    pick = np.isin(label, chosen)
    node_group, node = group_nodes(label[pick], corners[pick], xy.shape[0])
    own = np.bincount(node_group, minlength=size.size)[chosen].astype(np.float64)
    centre = np.column_stack([np.bincount(node_group, weights=xy[node, k], minlength=size.size)[chosen]
                              for k in (0, 1)]) / own[:, None]
    farthest = np.zeros(size.size)
    np.maximum.at(farthest, node_group, np.hypot(*(xy[node] - centre[np.searchsorted(chosen, node_group)]).T))
    reach = farthest[chosen] + th.quiet_reach * np.bincount(node_group, weights=spacing[node],
                                                            minlength=size.size)[chosen] / own
    on_big = np.zeros(xy.shape[0], dtype=bool)
    on_big[corners.ravel()] = True
    with np.errstate(divide="ignore", invalid="ignore"):
        track = ~(along / spacing > th.quiet_nearest)  # no spacing counts as a track node

    def within(flags: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """How many nodes of ``flags`` lie within the reach of the chosen groups ``rows``."""
        if not flags.any() or rows.size == 0:
            return np.zeros(rows.size)
        tree = context.tree if flags.all() else cKDTree(xy[flags], balanced_tree=False, compact_nodes=False)
        found = tree.query_ball_point(centre[rows], reach[rows], return_length=True, workers=-1)
        return np.asarray(found, dtype=np.float64)

    every = np.arange(chosen.size)
    total = within(np.ones(xy.shape[0], dtype=bool), every)
    rate = (within(on_big, every) - own) / np.maximum(total - own, 1.0)
    # The track count only for the regular neighbourhoods (in a random scatter none or few).
    regular = np.flatnonzero(rate < th.quiet_rate)
    island = np.zeros(size.size, dtype=bool)
    island[chosen[regular[2 * within(track, regular) < total[regular]]]] = True
    out[members[island[label]]] = True
    return out
