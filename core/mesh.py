"""Step 6 of CHETN-VI-47 and the one object the plugin trades in: the AdH-ready :class:`Mesh`.

Every producer (the pipeline, the AdH reader, a user's triangle layer) makes a ``Mesh`` through
the constructors here, and every consumer (the layer writers, the AdH writer, routing) reads it.
Compaction (only the nodes that are in an element, 0-based triangles, rings remapped), the
counter-clockwise orientation, the boundary rings and the element quality live here once.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import List, Optional, Sequence, Tuple

import numpy as np

from .topology import (
    bandwidth_order,
    boundary_rings,
    canonical_rings,
    orient_counter_clockwise,
    rings_polygon,
    signed_areas,
    spatial_order,
)

NO_ROW = -1  # node_rows of a node the mesher made (not an input point)
NUMBERINGS = ("bandwidth", "input")
# Where a node's z comes from: OUTPUT_NODES's depth_source holds the name, the log the text
# (indices are stored).
DEPTH_SOURCE_NAMES = ("sounding", "breakline", "soundings_linear", "soundings_mean", "raster", "shore",
                      "across_gap", "nearest")
DEPTH_SOURCES = (
    "sounding (the node is one)",
    "breakline (its z; where it has none, linear on the soundings' TIN)",
    "soundings (linear on their TIN, or on its nearest triangle just outside it)",
    "soundings (their mean round the node)",
    "depth raster",
    "shore level (no data reach the shore there)",
    "soundings and shore (linear across the gap between them)",
    "nearest data (beyond all of them)",
)
SOUNDING, MADE, SOUNDINGS_LINEAR, SOUNDINGS_MEAN, RASTER, SHORE, ACROSS_GAP, NEAREST = range(len(DEPTH_SOURCES))


@dataclass(frozen=True, eq=False)
class Mesh:
    """A finite-element triangle mesh, ready for AdH.

    ``nodes (N, 3) float64``: x, y, z of every node, each one in an element; node ``i`` has AdH
    id ``i + 1``. ``triangles (M, 3) int64``: 0-based into ``nodes``, counter-clockwise.
    ``materials (M,) int64``: >= 1. ``rings``: tuple of ``(k,) int64`` node-index arrays, the
    boundary rings of the mesh's own edges (exteriors clockwise, largest first, then holes
    counter-clockwise). ``boundary``: shapely (Multi)Polygon of the domain the mesh was made in,
    z at its vertices where known. ``node_rows (N,) int64``: the input row of each node
    (:data:`NO_ROW` for a node the mesher made). ``dropped_rows (d,) int64``,
    ``dropped_xyz (d, 3)`` and ``dropped_reasons`` (d strings): the input points in no element.
    ``crs``: authority id (or WKT) of x and y. ``z_is_depth``: z is a depth, positive down (else
    a bed elevation, positive up). ``depth_source (N,) int8``: where each node's z came from,
    an index into :data:`DEPTH_SOURCES` (None: a sounding, or a node the mesher made on the
    soundings' TIN); ``data_distance (N,)``: how far the nearest data is from each node (m;
    None: 0 for a sounding).
    """

    nodes: np.ndarray
    triangles: np.ndarray
    materials: np.ndarray
    rings: tuple
    boundary: object = None
    node_rows: Optional[np.ndarray] = None
    dropped_rows: np.ndarray = None
    dropped_xyz: np.ndarray = None
    dropped_reasons: tuple = ()
    crs: Optional[str] = None
    z_is_depth: bool = True
    depth_source: Optional[np.ndarray] = None
    data_distance: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        n = self.nodes.shape[0]
        if self.node_rows is None:
            object.__setattr__(self, "node_rows", np.arange(n, dtype=np.int64))
        if self.dropped_rows is None:
            object.__setattr__(self, "dropped_rows", np.zeros(0, dtype=np.int64))
            object.__setattr__(self, "dropped_xyz", np.zeros((0, 3)))
        if self.boundary is None:
            object.__setattr__(self, "boundary", rings_polygon(self.nodes, self.rings))

    @property
    def element_ids(self) -> np.ndarray:
        """``(M,) int64``: 1..M, the AdH element ids."""
        return np.arange(1, self.triangles.shape[0] + 1, dtype=np.int64)

    @property
    def boundary_nodes(self) -> np.ndarray:
        """``(b,) int64``: every node on a boundary ring, ascending."""
        return np.unique(np.concatenate(self.rings)) if self.rings else np.zeros(0, np.int64)

    @property
    def bed_elevation(self) -> np.ndarray:
        """``(N,)``: the bed elevation (positive up) of each node."""
        return -self.nodes[:, 2] if self.z_is_depth else self.nodes[:, 2].copy()

    @cached_property
    def quality(self) -> dict:
        """Per element ``area``, ``min_angle`` (degrees) and ``aspect_ratio``, each ``(M,)``."""
        return triangle_quality(self.nodes, self.triangles)

    def summary(self) -> str:
        """One log line: counts and element quality."""
        return (f"{self.nodes.shape[0]} nodes, {self.triangles.shape[0]} elements, {self.dropped_rows.size} dropped; "
                f"quality: {quality_summary(self.quality)}")

    def renumbered(self, order: np.ndarray) -> Mesh:
        """The same mesh with its nodes in ``order (N,)`` (new node ``i`` is old ``order[i]``)."""
        order = np.asarray(order, dtype=np.int64)
        new_index = np.empty_like(order)
        new_index[order] = np.arange(order.size)
        rings = canonical_rings(self.nodes[order, :2], [new_index[r] for r in self.rings])
        return replace(self, nodes=self.nodes[order], triangles=new_index[self.triangles], rings=tuple(rings),
                       node_rows=self.node_rows[order],
                       depth_source=None if self.depth_source is None else self.depth_source[order],
                       data_distance=None if self.data_distance is None else self.data_distance[order])

    def sources(self) -> Tuple[np.ndarray, np.ndarray]:
        """``(source (N,) int8, distance (N,))``: where each node's z came from (an index into
        :data:`DEPTH_SOURCES`) and how far the nearest data is; for a mesh made on the soundings,
        a sounding for each input node and "made" for the others."""
        source = self.depth_source
        if source is None:
            source = np.where(self.node_rows != NO_ROW, SOUNDING, MADE).astype(np.int8)
        distance = self.data_distance
        if distance is None:
            distance = np.where(self.node_rows != NO_ROW, 0.0, np.nan)
        return source, distance

    def numbered(self, numbering: str = "bandwidth") -> Mesh:
        """This mesh numbered for AdH: ``"bandwidth"`` renumbers the nodes by reverse
        Cuthill-McKee (AdH's solver works through the bandwidth and does not renumber; measured:
        23.1 s against 13.3 s CPU on the demo, and no step in 20 minutes with shuffled rows);
        ``"input"`` keeps the input order."""
        if numbering not in NUMBERINGS:
            raise ValueError(f"unknown numbering {numbering!r}; choose one of {', '.join(NUMBERINGS)}")
        if numbering == "input" or self.triangles.shape[0] == 0:
            return self
        return self.renumbered(bandwidth_order(self.triangles, self.nodes.shape[0], spatial_order(self.nodes[:, :2])))

    @classmethod
    def from_input(cls, xyz: np.ndarray, triangles: np.ndarray, *, material=1, boundary=None, rings=None,
                   dropped_rows: Optional[np.ndarray] = None, dropped_reasons: Sequence[str] = (),
                   crs: Optional[str] = None, z_is_depth: bool = True, node_order: Optional[np.ndarray] = None) -> Mesh:
        """Compact a mesh made on input points: ``triangles (M, 3)`` index ``xyz (n, 3)``; the
        nodes used by an element are numbered in input order, or in ``node_order`` (input rows;
        rows in no element are skipped), ``dropped_rows`` are the rest. ``rings``: the
        triangles' boundary rings as input rows, where already known."""
        in_element = np.bincount(triangles.ravel(), minlength=xyz.shape[0]) > 0
        used = np.flatnonzero(in_element) if node_order is None else node_order[in_element[node_order]]
        new_index = np.full(xyz.shape[0], -1, dtype=np.int64)
        new_index[used] = np.arange(used.size)
        compact = new_index[triangles]
        if rings is None:
            rings = boundary_rings(xyz[used, :2], compact)
        else:
            rings = canonical_rings(xyz[used, :2], [new_index[r] for r in rings])
        dropped_rows = np.zeros(0, np.int64) if dropped_rows is None else np.asarray(dropped_rows, np.int64)
        return cls(
            nodes=xyz[used], triangles=compact, materials=element_materials(compact.shape[0], material),
            rings=tuple(rings), boundary=boundary, node_rows=used,
            dropped_rows=dropped_rows, dropped_xyz=xyz[dropped_rows], dropped_reasons=tuple(dropped_reasons),
            crs=crs, z_is_depth=z_is_depth,
        )


def element_materials(count: int, material=1) -> np.ndarray:
    """Step 6: ``(count,) int64`` material numbers from one number for all or an ``(count,)`` array."""
    materials = np.broadcast_to(np.asarray(material, dtype=np.int64), (count,)).copy()
    if count and materials.min() < 1:
        raise ValueError("material numbers must be integers of at least 1 (AdH rejects 0 and negatives)")
    return materials


def mesh_from_corners(corner_xyz: np.ndarray, corner_ids: Optional[np.ndarray] = None,
                      materials: Optional[np.ndarray] = None, *, default_material: int = 1,
                      crs: Optional[str] = None, z_is_depth: bool = True,
                      tolerance: float = 1e-6) -> Tuple[Mesh, List[str]]:
    """A :class:`Mesh` from a user's triangles, and notes on what was changed.

    ``corner_xyz (M, 3, 3)``: the three corners of each triangle. ``corner_ids (M, 3)``: node
    ids of the corners (any integers, e.g. the n1, n2, n3 fields of an AutoMesh layer), or None
    to make nodes of the distinct corner positions. ``materials (M,)`` with NaN where missing.
    Nodes are renumbered 0..N-1 in id (or position) order, triangles turned counter-clockwise.
    """
    corner_xyz = np.asarray(corner_xyz, dtype=np.float64)
    if corner_xyz.ndim != 3 or corner_xyz.shape[1:] != (3, 3) or corner_xyz.shape[0] == 0:
        raise ValueError("the mesh layer has no triangles; give a layer of triangles (three corners each)")
    notes: List[str] = []
    flat = corner_xyz.reshape(-1, 3)
    if corner_ids is None:
        _, first, inverse = np.unique(flat[:, :2], axis=0, return_index=True, return_inverse=True)
    else:
        ids = np.asarray(corner_ids, dtype=np.int64).ravel()
        unique_ids, first, inverse = np.unique(ids, return_index=True, return_inverse=True)
        moved = np.abs(flat[:, :2] - flat[first[inverse.ravel()], :2]).max(axis=1) > tolerance
        if moved.any():
            k = int(np.flatnonzero(moved)[0])
            known, other = flat[first[inverse.ravel()[k]]], flat[k]
            raise ValueError(
                f"node {int(ids[k])} has two positions in the mesh layer ({known[0]}, {known[1]}) and "
                f"({other[0]}, {other[1]}); fix the edited triangles so that shared nodes coincide")
        if not np.array_equal(unique_ids, np.arange(1, unique_ids.size + 1)):
            notes.append(f"node ids renumbered 1..{unique_ids.size} (the layer's ids had gaps)")
    nodes = flat[first]
    if np.isnan(nodes[:, 2]).any():
        raise ValueError("the mesh layer's vertices have no Z (depth); export the mesh output of AutoMesh, which keeps z")
    triangles = inverse.ravel().reshape(-1, 3).astype(np.int64)
    clockwise = signed_areas(nodes[:, :2] - nodes[:, :2].mean(axis=0), triangles) < 0
    if clockwise.any():
        triangles = orient_counter_clockwise(nodes[:, :2], triangles)
        notes.append(f"{int(clockwise.sum())} clockwise triangles turned counter-clockwise")
    if materials is None:
        element_material = np.full(triangles.shape[0], default_material, dtype=np.int64)
    else:
        values = np.asarray(materials, dtype=np.float64)
        element_material = np.where(np.isfinite(values), values, default_material).astype(np.int64)
    mesh = Mesh(nodes=nodes, triangles=triangles, materials=element_materials(triangles.shape[0], element_material),
                rings=tuple(boundary_rings(nodes[:, :2], triangles)), crs=crs, z_is_depth=z_is_depth)
    return mesh, notes


def _edge_squares(xy: np.ndarray, triangles: np.ndarray):
    """``(sa, sb, sc, signed_area)``: the squared lengths of the edges opposite each corner and
    the signed area (> 0 counter-clockwise), each ``(m,)``; every coordinate gathered once."""
    x, y = xy[:, 0], xy[:, 1]
    xa, xb, xc = x[triangles[:, 0]], x[triangles[:, 1]], x[triangles[:, 2]]
    ya, yb, yc = y[triangles[:, 0]], y[triangles[:, 1]], y[triangles[:, 2]]
    sa = (xc - xb) ** 2 + (yc - yb) ** 2
    sb = (xa - xc) ** 2 + (ya - yc) ** 2
    sc = (xb - xa) ** 2 + (yb - ya) ** 2
    return sa, sb, sc, 0.5 * ((xb - xa) * (yc - ya) - (yb - ya) * (xc - xa))


def _smallest_angle(sa: np.ndarray, sb: np.ndarray, sc: np.ndarray):
    """``(min_angle (m,) degrees, shortest (m,), longest (m,))`` from the squared edge lengths."""
    shortest = np.minimum(np.minimum(sa, sb), sc)
    longest = np.maximum(np.maximum(sa, sb), sc)
    middle = sa + sb + sc - shortest - longest
    with np.errstate(invalid="ignore", divide="ignore"):
        # The smallest angle is opposite the shortest edge (law of cosines).
        cosine = (middle + longest - shortest) / (2.0 * np.sqrt(middle * longest))
        min_angle = np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))
    return np.nan_to_num(min_angle), shortest, longest


def min_angles(xy: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """``(m,)``: the smallest angle of each triangle, degrees (``triangle_quality``'s, cheaper)."""
    return _smallest_angle(*_edge_squares(xy, triangles)[:3])[0]


def areas_and_min_angles(xy: np.ndarray, triangles: np.ndarray):
    """``(signed_area (m,), min_angle (m,) degrees)`` of each triangle, the coordinates gathered once."""
    sa, sb, sc, signed = _edge_squares(xy, triangles)
    return signed, _smallest_angle(sa, sb, sc)[0]


def triangle_quality(xy: np.ndarray, triangles: np.ndarray) -> dict:
    """Per-triangle ``area``, ``min_angle`` (degrees) and ``aspect_ratio`` (longest edge over the
    shortest altitude; 1.15 for an equilateral triangle), each ``(m,) float64``."""
    sa, sb, sc, signed = _edge_squares(xy, triangles)
    area = np.abs(signed)
    min_angle, _, longest = _smallest_angle(sa, sb, sc)
    with np.errstate(invalid="ignore", divide="ignore"):
        aspect = longest / (2.0 * area)
    return {"area": area, "min_angle": min_angle, "aspect_ratio": aspect}


def quality_summary(quality: dict) -> str:
    """One log line: min and median angle, and how many elements fall below 20 and 10 degrees."""
    angles = quality["min_angle"]
    if angles.size == 0:
        return "no elements"
    return (
        f"min angle {angles.min():.1f} deg, median {np.median(angles):.1f} deg; "
        f"{int((angles < 20).sum())} elements below 20 deg, {int((angles < 10).sum())} below 10 deg"
    )
