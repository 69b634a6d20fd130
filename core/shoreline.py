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


def polygon_parts(geometry) -> list:
    """The non-empty parts of a (Multi)Polygon, as a list."""
    return [g for g in getattr(geometry, "geoms", [geometry]) if not g.is_empty]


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
    """``water`` and ``land``: shapely (Multi)Polygons or None, in the mesh's CRS; ``extent``:
    the model area the user drew (or None), which no mesh leaves."""

    water: Optional[object] = None
    land: Optional[object] = None
    extent: Optional[object] = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "water", check_polygons(self.water, "WATER"))
        object.__setattr__(self, "land", check_polygons(self.land, "LAND"))
        object.__setattr__(self, "extent", check_polygons(self.extent, "EXTENT"))
        for geometry in (self.water, self.land, self.extent):
            if geometry is not None:
                shapely.prepare(geometry)

    @property
    def given(self) -> bool:
        return self.has_shore or self.extent is not None

    @property
    def has_shore(self) -> bool:
        """A shoreline (WATER or LAND) is given, not only an extent."""
        return self.water is not None or self.land is not None

    def outside_extent(self, xy: np.ndarray) -> np.ndarray:
        """``(n,) bool``: points of ``xy (n, 2)`` outside ``extent`` (none without one)."""
        if self.extent is None:
            return np.zeros(xy.shape[0], dtype=bool)
        return ~shapely.intersects_xy(self.extent, xy[:, 0], xy[:, 1])

    def excludes(self, xy: np.ndarray) -> np.ndarray:
        """``(n,) bool``: points of ``xy (n, 2)`` on land or outside the extent."""
        return self.on_land(xy) | self.outside_extent(xy)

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
        """``domain`` inside ``water`` and ``extent`` and outside ``land`` (a (Multi)Polygon, maybe empty)."""
        for limit in (self.water, self.extent):
            if limit is not None:
                domain = shapely.intersection(domain, limit)
        if self.land is not None:
            domain = shapely.difference(domain, self.land)
        return polygonal(domain)

    def shore(self, box=None):
        """The shoreline as lines (the rings of ``water`` and ``land``), within ``box`` (a
        shapely geometry's bounds, or None for all of it)."""
        lines = [shapely.boundary(g) for g in (self.water, self.land) if g is not None]
        if box is not None:
            lines = [shapely.clip_by_rect(line, *shapely.bounds(box)) for line in lines]
        return shapely.union_all(lines) if len(lines) > 1 else lines[0]


    def dry_shares(self, corners: np.ndarray, progress=None) -> np.ndarray:
        """``(m,)``: the share of the area of each triangle ``corners (m, 3, 2)`` that is dry
        (inside LAND, outside WATER or outside the EXTENT)."""
        from shapely.strtree import STRtree

        from .progress import as_progress

        share = np.zeros(corners.shape[0])
        if corners.shape[0] == 0:
            return share
        low, high = corners.reshape(-1, 2).min(axis=0), corners.reshape(-1, 2).max(axis=0)
        box = shapely.box(*(low - 1.0), *(high + 1.0))
        dry = as_progress(progress).during(lambda: polygonal(shapely.difference(box, self.clip(box))))
        if dry.is_empty:
            return share
        # Tiles of the dry area with few vertices each: an overlay of a small triangle with a
        # detailed coastline costs the coastline's size, with a tile only the tile's.
        side = int(min(max(np.ceil(np.sqrt(shapely.get_num_coordinates(dry) / 200.0)), 1), 200))
        xs, ys = np.linspace(box.bounds[0], box.bounds[2], side + 1), np.linspace(box.bounds[1], box.bounds[3], side + 1)
        cells = shapely.box(*np.meshgrid(xs[:-1], ys[:-1]), *np.meshgrid(xs[1:], ys[1:])).ravel()
        tiles = shapely.intersection(dry, cells)
        tiles = tiles[shapely.area(tiles) > 0]
        triangles = shapely.polygons(corners)
        element, tile = STRtree(tiles).query(triangles, predicate="intersects")
        if element.size:
            np.add.at(share, element, shapely.area(shapely.intersection(triangles[element], tiles[tile])))
        return share / np.maximum(shapely.area(triangles), 1e-300)


DRY_SHARE = 0.01  # share of an element's area dry above which a soundings mesh with a shoreline drops it
REACH_ELEMENTS = 5.0  # the model area reaches this many element sizes past the soundings towards the shore
REACH_STEPS = 4  # buffers of the outline and the shore whose overlaps make up the water across a gap


def across_the_gaps(outline, shore, reach: float, progress=None):
    """The water between ``outline`` and the ``shore`` lines where they are about ``reach`` apart
    or less: the points whose distances to the two add up to no more than ``reach`` and a step
    (``reach`` / REACH_STEPS), as the union of the overlaps of REACH_STEPS buffers of each whose
    radii add up so. A gap that wide is bridged from the soundings to the shore; the open sea
    beside it is not grown. Where the sum is close to the limit the overlaps leave slits, which
    :func:`model_water` closes."""
    from .progress import as_progress

    progress = as_progress(progress)
    step = reach / REACH_STEPS
    pieces = []
    for k in range(1, REACH_STEPS + 1):
        stage = progress.step((k - 1) / REACH_STEPS, k / REACH_STEPS)
        near_outline = stage.step(0.0, 0.4).during(shapely.buffer, outline, k * step, quad_segs=4)
        near_shore = stage.step(0.4, 0.8).during(shapely.buffer, shore, reach - k * step + step, quad_segs=4)
        pieces.append(stage.step(0.8, 1.0).during(shapely.intersection, near_outline, near_shore))
    return polygonal(shapely.union_all(pieces))


def model_water(outline, shoreline: Shoreline, reach: float, progress=None) -> Tuple[object, List[str]]:
    """``(water, notes)``: the water a quality mesh fills when a shoreline is given: the model
    area inside WATER and outside LAND, its islands the shoreline's. The model area is the
    shoreline's ``extent`` where given; else the soundings' ``outline`` closed by ``reach`` (the
    gaps between survey lines or patches of data up to twice ``reach`` wide bridged), its holes
    filled (a gap in the data is no island), and reaching the shore across the gaps between it
    and the shore up to ``reach`` wide (:func:`across_the_gaps`). Without an extent, only the
    parts of the water that hold soundings are kept. An extent without WATER or LAND only clips
    the outline."""
    from .progress import as_progress

    progress = as_progress(progress)
    extent = shoreline.extent
    if not shoreline.has_shore:  # an extent alone: without a shore no gap can be told from an island
        area = outline
    elif extent is not None:
        area = extent
    else:
        closed = outline
        if reach > 0:
            grown = progress.step(0.0, 0.1).during(shapely.buffer, outline, reach, quad_segs=4)
            closed = progress.step(0.1, 0.2).during(shapely.buffer, grown, -reach, quad_segs=4)
        area = shapely.union_all([shapely.Polygon(part.exterior) for part in polygon_parts(closed)] +
                                 [shapely.Polygon(part.exterior) for part in polygon_parts(outline)])
        if reach > 0:
            box = shapely.buffer(shapely.envelope(outline), 2.0 * reach)
            shore = shapely.simplify(shoreline.shore(box), 0.1 * reach)
            bridged = across_the_gaps(outline, shore, reach, progress.step(0.2, 0.6))
            step = reach / REACH_STEPS

            def joined():  # no slit between the soundings, the water across the gaps and the shore
                merged = shapely.buffer(shapely.buffer(shapely.union(area, bridged), step, quad_segs=4), -step,
                                        quad_segs=4)
                return shapely.union(merged, shapely.intersection(shapely.buffer(merged, step, quad_segs=4),
                                                                  shapely.buffer(shore, step, quad_segs=4)))

            area = progress.step(0.6, 0.8).during(joined)
            area = shapely.union_all([shapely.Polygon(part.exterior) for part in polygon_parts(area)])  # no gap is an island
    water = progress.step(0.8, 1.0).during(shoreline.clip, area)
    if extent is None:
        shapely.prepare(outline)
        water = polygonal(shapely.union_all([p for p in polygon_parts(water) if shapely.intersects(p, outline)] or
                                            [shapely.Polygon()]))
    if shapely.is_empty(water):
        raise ValueError("the model area holds no water of the shoreline: check that the shoreline layers, the "
                         "EXTENT and the points overlap and are in the right CRS")
    added = float(shapely.area(water) - shapely.area(shapely.intersection(water, outline)))
    how = ("the soundings' outline within the EXTENT" if not shoreline.has_shore else "the EXTENT given"
           if extent is not None else f"the soundings' outline, its gaps filled, reaching the shore across gaps up to "
           f"{reach:,.0f} m")
    from .units import area_text

    notes = [f"model area: {how}; {area_text(float(shapely.area(water)))} of water, {area_text(added)} of it "
             "beyond the soundings"]
    return water, notes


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


__all__ = ["ON_LAND", "REACH_ELEMENTS", "Shoreline", "breakline_segments", "check_lines", "check_polygons",
           "densified", "lines_within", "model_water", "noded_lines", "polygon_parts", "resample_polyline", "z_along"]
