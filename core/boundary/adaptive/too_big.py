"""Rule 2 of the adaptive boundary: a triangle too big for its place.

A Delaunay triangle's circumcircle is empty, so a triangle much larger than the spacing of its
nodes spans a place with no nodes: land, or the outside. Size is judged against the coarsest
corner, so that an abrupt change of spacing does not look like land.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .context import CarveContext


@dataclass(frozen=True)
class TooBigThresholds:
    """Both ratios to the coarsest corner's spacing, both scaled by ``tightness``. Chosen on the
    fidelity benchmark as the values with the best iou on every case with one setting
    (docs/tuning-log.md, "Too big")."""

    radius: float = 0.8
    """Circumradius above which a triangle is too big. A well-shaped water triangle's is about
    0.58 of its edge; the void of a node missing from a regular grid is 1.0-1.05 spacings."""
    edge: float = 1.3
    """Longest edge above which a triangle is too big. Water triangles of the real meshes have a
    median of 1.00-1.01, and at most 1.61 in a regular scatter; the webbed ones 1.01-1.04, which
    is why nodes alone cannot tell them apart."""

    def tightened(self, tightness: float) -> TooBigThresholds:
        return replace(self, radius=self.radius * tightness, edge=self.edge * tightness)


def too_big(context: CarveContext, thresholds: TooBigThresholds) -> np.ndarray:
    """``(m,) bool``: the triangles too big for their place."""
    shapes, coarsest = context.shapes, context.coarsest
    with np.errstate(divide="ignore", invalid="ignore"):
        return (shapes.radius / coarsest > thresholds.radius) | (shapes.longest / coarsest > thresholds.edge)
