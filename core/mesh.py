"""Step 6 of CHETN-VI-47 and the result of the pipeline: the :class:`Mesh`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np


@dataclass(frozen=True)
class Mesh:
    """A finite-element triangle mesh made from a scatter set.

    ``nodes (n, 3) float64``: the input nodes, in input order. ``triangles (m, 3) int64``:
    0-based indices into ``nodes``, counter-clockwise. ``boundary``: shapely (Multi)Polygon.
    ``boundary_rings``: tuple of ``(k,) int64`` node-index arrays, exterior rings clockwise,
    holes counter-clockwise; ``boundary_nodes`` is the first ring. ``dropped (d,) int64``: the
    nodes in no element, with ``dropped_reasons`` (d strings). ``element_ids (m,)`` run 1..m and
    ``materials (m,)`` are >= 1. ``crs``: authority id or WKT of x and y, where known.
    """

    nodes: np.ndarray
    triangles: np.ndarray
    boundary: object
    boundary_rings: tuple
    dropped: np.ndarray
    dropped_reasons: tuple
    element_ids: np.ndarray
    materials: np.ndarray
    crs: Optional[str] = None

    @property
    def boundary_nodes(self) -> np.ndarray:
        return self.boundary_rings[0] if self.boundary_rings else np.zeros(0, np.int64)

    @property
    def mesh_nodes(self) -> np.ndarray:
        """``(N,) int64``: indices of the nodes used by an element, ascending (AdH order)."""
        return np.unique(self.triangles)

    @property
    def node_ids(self) -> np.ndarray:
        """``(n,) int64``: the 1-based AdH id of every input node, 0 for dropped nodes."""
        ids = np.zeros(self.nodes.shape[0], dtype=np.int64)
        used = self.mesh_nodes
        ids[used] = np.arange(1, used.size + 1)
        return ids


def format_elements(triangles: np.ndarray, material=1) -> tuple:
    """Step 6: ``(element_ids (m,), materials (m,))`` for ``triangles (m, 3)``: ids 1..m and a
    material number per element (one number for all, or an ``(m,)`` array)."""
    count = triangles.shape[0]
    materials = np.broadcast_to(np.asarray(material, dtype=np.int64), (count,)).copy()
    if count and materials.min() < 1:
        raise ValueError("material numbers must be integers of at least 1 (AdH rejects 0 and negatives)")
    return np.arange(1, count + 1, dtype=np.int64), materials


def triangle_quality(xy: np.ndarray, triangles: np.ndarray) -> dict:
    """Per-triangle ``area``, ``min_angle`` (degrees) and ``aspect_ratio`` (longest edge over the
    shortest altitude; 1.15 for an equilateral triangle), each ``(m,) float64``."""
    a, b, c = (xy[triangles[:, k], :2] for k in range(3))
    ab, bc, ca = b - a, c - b, a - c
    area = 0.5 * np.abs(ab[:, 0] * (-ca[:, 1]) - ab[:, 1] * (-ca[:, 0]))
    lengths = np.stack([np.hypot(*bc.T), np.hypot(*ca.T), np.hypot(*ab.T)], axis=1)  # opposite a, b, c
    with np.errstate(invalid="ignore", divide="ignore"):
        # Law of cosines for the angle opposite each edge.
        la, lb, lc = lengths[:, 0], lengths[:, 1], lengths[:, 2]
        cos_a = (lb**2 + lc**2 - la**2) / (2 * lb * lc)
        cos_b = (la**2 + lc**2 - lb**2) / (2 * la * lc)
        cos_c = (la**2 + lb**2 - lc**2) / (2 * la * lb)
        angles = np.degrees(np.arccos(np.clip(np.stack([cos_a, cos_b, cos_c], axis=1), -1.0, 1.0)))
        longest = lengths.max(axis=1)
        aspect = longest / (2.0 * area / longest)
    return {"area": area, "min_angle": np.nan_to_num(angles.min(axis=1)), "aspect_ratio": aspect}


def quality_summary(quality: dict) -> str:
    """One log line: min and median angle, and how many elements fall below 20 and 10 degrees."""
    angles = quality["min_angle"]
    if angles.size == 0:
        return "no elements"
    return (
        f"min angle {angles.min():.1f} deg, median {np.median(angles):.1f} deg; "
        f"{int((angles < 20).sum())} elements below 20 deg, {int((angles < 10).sum())} below 10 deg"
    )
