"""Rule 3 of the adaptive boundary: levee strips, the land between two close rows of nodes.

Two rows of nodes closer together than the element size (the banks of a levee, a jetty, a
breakwater) leave a strip of triangles that are thin for their place. Where the banks' nodes
are staggered the nearest node across is further than the banks are apart, so a strip is also
found as a chain of caps, each with one bank edge facing water. Between survey tracks the thin
triangles are needles whose long edges face other needles, so they never chain; a creek
narrower than an element has land, not water, beyond its banks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...rows import row_max
from .context import CarveContext
from .groups import facing, group_nodes, groups, in_groups, reached


@dataclass(frozen=True)
class LeveeThresholds:
    """Ratios unless a field says otherwise; docs/tuning-log.md ("Levee strips") has the
    measurements."""

    thinness: float = 0.45
    """Height over the longest edge / the corners' median element size below which a triangle
    is thin for a strip: the Mississippi's webbed levee triangles have a median of 0.37, its
    water ones 0.75."""
    bank_distance: float = 0.6
    """Other bank (``spacing.across``) / element size below which a node's other bank is close.
    Levees whose banks are further apart are as thick as water and stay meshed."""
    strip_triangles: int = 8
    """(count) Thin triangles side by side that make a strip; fewer are scatter quirks."""
    chain_thinness: float = 0.5
    """Height over the longest edge / median corner element size of a cap in a chain. At 0.6
    and 0.7 Shinnecock's island stayed as it was and water was cut along shores (Mississippi
    miss 0.0034 and 0.0318)."""
    bank_edge: float = 0.9
    """Of a triangle's longest edge: an edge this long can lie along a bank."""
    chain_gap: int = 3
    """(count) Links missing in a row that a chain bridges (where a bank faces a thin water
    triangle)."""
    stranded: float = 0.25
    """Share of a removed strip's nodes left in no triangle above which it lies along a shore:
    a strip along a shore strands its outer row, about half its nodes, a levee between two
    waters none. From a quarter to 0.45 the meshes are the same but on the Coos Bay survey; at
    a tenth 20,000 random nodes lose a hole."""


@dataclass(frozen=True)
class LeveeShapes:
    """``strip (m,) bool``: thin for their place with every corner's other bank close; ``thin
    (m,) bool``: thin enough to be a cap of a chain."""

    strip: np.ndarray
    thin: np.ndarray


def levee_shapes(context: CarveContext, thresholds: LeveeThresholds) -> LeveeShapes:
    """The shapes rule 3 looks for: the height over the longest edge against the corners'
    median element size, and each corner's other bank against its element size."""
    triangles, element = context.triangles, context.spacing.element
    a, b, c = element[triangles[:, 0]], element[triangles[:, 1]], element[triangles[:, 2]]
    middle = np.maximum(np.minimum(a, b), np.minimum(np.maximum(a, b), c))  # the median of three, exactly, without a sort
    with np.errstate(divide="ignore", invalid="ignore"):
        thinness = context.shapes.height / middle
        banks_close = row_max((context.spacing.across / element)[triangles]) < thresholds.bank_distance
    return LeveeShapes(strip=(thinness < thresholds.thinness) & banks_close, thin=thinness < thresholds.chain_thinness)


def levee_strips(context: CarveContext, thresholds: LeveeThresholds, shapes: LeveeShapes,
                 big: np.ndarray) -> np.ndarray:
    """``(m,) bool``: the triangles of levee strips: ``strip`` ones or caps of a chain of ``thin``
    ones, in strips of at least ``strip_triangles`` (a lone thin triangle between two close nodes
    is common in any scatter and means nothing). ``big (m,) bool``: the triangles that a bank
    facing them does not face water by: too big for their place (rule 2), or, on the second look
    after the carving, those too big that it removed."""
    neighbours, thin = context.neighbours, shapes.thin
    chains = _cap_chains(context, thresholds, thin, big)
    for _ in range(thresholds.chain_gap):  # a thin triangle between a link of a chain and a strip is a link
        near = reached(neighbours, chains) & thin & ~chains
        if not near.any():
            break
        candidates = np.flatnonzero(near)
        across, inside = facing(neighbours, candidates)
        links = inside & (chains[across] | shapes.strip[across])
        chains[candidates[links.sum(axis=1) >= 2]] = True
    return in_groups(shapes.strip | chains, neighbours, thresholds.strip_triangles)


def _cap_chains(context: CarveContext, thresholds: LeveeThresholds, thin: np.ndarray, big: np.ndarray) -> np.ndarray:
    """``(m,) bool``: ``thin`` triangles with exactly one bank edge (at least ``bank_edge`` of
    their longest) facing water (a triangle neither thin nor ``big``), whose two other edges
    both face such caps: the triangles between two rows of nodes closer together than their
    spacing along the rows, with water on both sides. The outside of the triangulation is no
    bank (the carving starts there anyway)."""
    thin_ones = np.flatnonzero(thin)  # the only candidates, a fraction of all
    across, inside = facing(context.neighbours, thin_ones)
    length = context.shapes.edges[thin_ones]
    bank = (length >= thresholds.bank_edge * length.max(axis=1, keepdims=True)) & inside & ~(thin | big)[across]
    cap = np.zeros_like(thin)
    cap[thin_ones] = bank.sum(axis=1) == 1
    chained = cap[thin_ones] & ((~bank & inside & cap[across]).sum(axis=1) == 2)
    out = np.zeros_like(thin)
    out[thin_ones[chained]] = True
    return out


def stranded_strips(context: CarveContext, thresholds: LeveeThresholds, removed: np.ndarray,
                    keep: np.ndarray) -> np.ndarray:
    """``(m,) bool``: the groups of ``removed`` levee triangles (edge-connected) more than
    ``stranded`` of whose nodes are in no ``keep`` triangle: a levee has water on both banks, so
    such a strip lies along a shore."""
    triangles, n = context.triangles, context.n
    out = np.zeros(keep.size, dtype=bool)
    members, label = groups(removed, context.neighbours)
    if members.size == 0:
        return out
    count = np.bincount(triangles[keep].ravel(), minlength=n)
    group, node = group_nodes(label, triangles[members], n)
    group_count = int(label.max()) + 1
    stranded = np.bincount(group, weights=count[node] == 0, minlength=group_count)
    out[members[(stranded > thresholds.stranded * np.bincount(group, minlength=group_count))[label]]] = True
    return out
