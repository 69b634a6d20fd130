"""What the user already knows about the water: a shoreline (``WATER`` and ``LAND`` polygons)
and lines the mesh must follow (``BREAKLINES``).

The water domain is the detected (or given) one inside ``water`` and outside ``land``. A
sounding on the shoreline itself is water. Breaklines are noded where they cross (so that
every piece is a constrained edge) and their vertices keep the line's z where it has one
(NaN where not: the caller takes it from the soundings).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np
import shapely

from .scatter import ON_LAND


def polygonal(geometry):
    """The (Multi)Polygon parts of ``geometry`` (what an overlay or ``make_valid`` may mix with
    lines and points) as one (Multi)Polygon; an empty Polygon when there are none."""
    polygons = [g for g in getattr(geometry, "geoms", [geometry]) if g.geom_type in ("Polygon", "MultiPolygon")]
    return shapely.union_all(polygons) if polygons else shapely.Polygon()


def check_polygons(geometry, name: str):
    """``geometry`` (shapely, or None) as a valid (Multi)Polygon, or a ``ValueError`` naming
    ``name`` and the fix."""
    if geometry is None:
        return None
    if shapely.is_empty(geometry):
        raise ValueError(f"the {name} layer has no polygon; give polygons, or leave {name} empty")
    if not shapely.is_valid(geometry):
        raise ValueError(f"the {name} layer has invalid polygons ({shapely.is_valid_reason(geometry)}); "
                         "run 'Fix geometries' on it first")
    polygons = polygonal(geometry)
    if polygons.is_empty or shapely.area(geometry) <= 0:
        raise ValueError(f"the {name} layer must hold polygons with an area (it has {geometry.geom_type}); "
                         "give a polygon layer")
    return shapely.force_2d(polygons)


@dataclass(frozen=True)
class Shoreline:
    """``water`` and ``land``: shapely (Multi)Polygons or None, in the mesh's CRS."""

    water: Optional[object] = None
    land: Optional[object] = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "water", check_polygons(self.water, "WATER"))
        object.__setattr__(self, "land", check_polygons(self.land, "LAND"))
        for geometry in (self.water, self.land):
            if geometry is not None:
                shapely.prepare(geometry)

    @property
    def given(self) -> bool:
        return self.water is not None or self.land is not None

    def on_land(self, xy: np.ndarray, tolerance: float = 0.0) -> np.ndarray:
        """``(n,) bool``: points of ``xy (n, 2)`` outside ``water`` or strictly inside ``land``
        (a point within ``tolerance`` of the shoreline is water)."""
        dry = np.zeros(xy.shape[0], dtype=bool)
        if self.water is not None:
            inside = shapely.intersects_xy(self.water, xy[:, 0], xy[:, 1])
            near = ~inside
            if tolerance > 0 and near.any():
                points = shapely.points(xy[near])
                inside[near] = shapely.dwithin(self.water, points, tolerance)
            dry |= ~inside
        if self.land is not None:
            inside = shapely.contains_xy(self.land, xy[:, 0], xy[:, 1])
            if tolerance > 0 and inside.any():
                points = shapely.points(xy[inside])
                inside[inside] = ~shapely.dwithin(self.land.boundary, points, tolerance)
            dry |= inside
        return dry

    def clip(self, domain):
        """``domain`` inside ``water`` and outside ``land`` (a (Multi)Polygon, maybe empty)."""
        if self.water is not None:
            domain = shapely.intersection(domain, self.water)
        if self.land is not None:
            domain = shapely.difference(domain, self.land)
        return polygonal(domain)


def check_lines(lines: Optional[Sequence[np.ndarray]]) -> List[np.ndarray]:
    """The breaklines as ``(k, 3)`` arrays (z NaN where the line has none), at least two
    distinct vertices each; a ``ValueError`` for a line that is not finite."""
    checked = []
    for index, line in enumerate(lines or ()):
        line = np.asarray(line, dtype=np.float64)
        if line.ndim != 2 or line.shape[1] not in (2, 3):
            raise ValueError(f"breakline {index + 1} is not a list of (x, y[, z]) vertices")
        if line.shape[1] == 2:
            line = np.column_stack([line, np.full(line.shape[0], np.nan)])
        if not np.isfinite(line[:, :2]).all():
            raise ValueError(f"breakline {index + 1} has a vertex without finite x and y; run 'Fix geometries'")
        keep = np.ones(line.shape[0], dtype=bool)
        keep[1:] = (np.diff(line[:, :2], axis=0) != 0).any(axis=1)
        line = line[keep]
        if line.shape[0] >= 2:
            checked.append(line)
    return checked


def noded_lines(lines: Sequence[np.ndarray]) -> List[np.ndarray]:
    """``lines`` (``(k, 3)`` each) split where they cross one another or themselves, so that
    every segment is a constrained edge that meets others only at its ends. The crossing points
    have z NaN (the caller takes it from the soundings); other vertices keep theirs."""
    if not lines:
        return []
    geometry = shapely.union_all([shapely.LineString(line[:, :2]) for line in lines])
    pieces = [np.asarray(g.coords)[:, :2] for g in getattr(geometry, "geoms", [geometry]) if not g.is_empty]
    known = np.concatenate(lines)
    from scipy.spatial import cKDTree

    tree = cKDTree(known[:, :2])
    extent = float(np.ptp(known[:, :2], axis=0).max()) or 1.0
    out = []
    for piece in pieces:
        distance, nearest = tree.query(piece, k=1)
        z = np.where(distance <= 1e-9 * extent, known[nearest, 2], np.nan)
        out.append(np.column_stack([piece, z]))
    for line in lines:  # a crossing takes the z of a line through it, interpolated along that line
        finite = np.isfinite(line[:, 2])
        if finite.sum() < 2:
            continue
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(line[:, :2], axis=0).T))])
        geometry = shapely.LineString(line[:, :2])
        for piece in out:
            missing = np.flatnonzero(~np.isfinite(piece[:, 2]))
            if missing.size == 0:
                continue
            points = shapely.points(piece[missing, :2])
            near = shapely.distance(geometry, points) <= 1e-9 * extent
            where = shapely.line_locate_point(geometry, points[near])
            inside = (where >= along[finite][0]) & (where <= along[finite][-1])
            piece[missing[near][inside], 2] = np.interp(where[inside], along[finite], line[finite, 2])
    return out


def z_along(line: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """``(q,)``: the z of ``line (k, 3)`` at the points ``xy (q, 2)`` on it, interpolated along
    the segment each lies on; NaN where an end of that segment has none (GEOS's overlays would
    invent one)."""
    along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(line[:, :2], axis=0).T))])
    where = shapely.line_locate_point(shapely.LineString(line[:, :2]), shapely.points(xy))
    segment = np.clip(np.searchsorted(along, where, side="right") - 1, 0, line.shape[0] - 2)
    t = (where - along[segment]) / np.maximum(along[segment + 1] - along[segment], 1e-300)
    return line[segment, 2] + t * (line[segment + 1, 2] - line[segment, 2])


def lines_within(lines: Sequence[np.ndarray], polygon) -> List[np.ndarray]:
    """The parts of ``lines`` (``(k, 2 or 3)``) inside ``polygon``, z from :func:`z_along`."""
    out = []
    flat = shapely.force_2d(polygon)
    shapely.prepare(flat)
    for line in check_lines(lines):
        inside = shapely.intersection(shapely.LineString(line[:, :2]), flat)
        for part in shapely.get_parts(shapely.line_merge(inside) if inside.geom_type == "MultiLineString" else inside):
            if part.geom_type == "LineString" and part.length > 0:
                xy = shapely.get_coordinates(part)
                out.append(np.column_stack([xy, z_along(line, xy)]))
    return out


MAX_SAMPLES_PER_SEGMENT = 100_000


def resample_polyline(line: np.ndarray, spacing, finest: float) -> np.ndarray:
    """``line (k, 3)`` with vertices added along each segment so that they are ``spacing(xy
    (q, 2)) -> (q,)`` apart (placed uniformly in the integral of ds / spacing; never closer than
    ``finest`` is sampled). Its own vertices stay (corners, crossings); z is interpolated along
    a segment where both its ends have one, NaN otherwise."""
    pieces = [line[:1]]
    for a, b in zip(line[:-1], line[1:]):
        length = float(np.hypot(*(b[:2] - a[:2])))
        count = int(min(max(np.ceil(2.0 * length / finest), 2), MAX_SAMPLES_PER_SEGMENT))
        t = np.linspace(0.0, 1.0, count)
        inverse = 1.0 / np.maximum(spacing(a[:2] + t[:, None] * (b[:2] - a[:2])), finest)
        elements = np.concatenate([[0.0], np.cumsum(0.5 * (inverse[1:] + inverse[:-1]) * np.diff(t) * length)])
        parts = max(int(round(float(elements[-1]))), 1)
        where = np.interp(np.linspace(0.0, float(elements[-1]), parts + 1)[1:], elements, t)
        where[-1] = 1.0
        pieces.append(np.column_stack([a[:2] + where[:, None] * (b[:2] - a[:2]), a[2] + where * (b[2] - a[2])]))
        pieces[-1][-1] = b  # the segment's end exactly
    return np.concatenate(pieces)


def densified(lines: Sequence[np.ndarray], tree, typical_spacing: float) -> List[np.ndarray]:
    """``lines`` (``(k, 3)``) resampled so that along each segment their vertices are about as
    far apart as the nodes round them (the distance to the second-nearest node of the KD-tree
    ``tree``, at least ``typical_spacing``): a constrained edge much longer than the spacing
    round it would make long triangles that the boundary carving takes for land."""
    def spacing(xy):
        return tree.query(xy, k=2)[0][:, 1]

    return [resample_polyline(line, spacing, typical_spacing) for line in lines]


def breakline_segments(lines: Sequence[np.ndarray]) -> Tuple[np.ndarray, np.ndarray]:
    """``(vertices (p, 3), edges (e, 2))`` of the noded ``lines``: each distinct vertex once
    (z NaN where no line gives one), each segment as a pair of vertex indices."""
    if not lines:
        return np.zeros((0, 3)), np.zeros((0, 2), dtype=np.int64)
    stacked = np.concatenate(lines)
    unique, inverse = np.unique(stacked[:, :2], axis=0, return_inverse=True)
    inverse = inverse.ravel()
    z = np.full(unique.shape[0], np.nan)
    has_z = np.isfinite(stacked[:, 2])
    z[inverse[has_z]] = stacked[has_z, 2]  # a vertex on several lines takes one of their z
    edges, offset = [], 0
    for line in lines:
        index = inverse[offset:offset + line.shape[0]]
        edges.append(np.column_stack([index[:-1], index[1:]]))
        offset += line.shape[0]
    edges = np.concatenate(edges)
    edges = edges[edges[:, 0] != edges[:, 1]]
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    return np.column_stack([unique, z]), edges


__all__ = ["ON_LAND", "Shoreline", "breakline_segments", "check_lines", "check_polygons", "densified", "lines_within",
           "noded_lines", "resample_polyline", "z_along"]
