"""The shoreline of a raster where its bed crosses a level: the contour of the bilinear surface
through the cell centres (marching squares), the same surface a quality mesh reads its depths
from, so the mesh reaches the real shore and not the last wet cell.

Each cell square (four neighbouring centres) is cut where the bed crosses the level along its
edges, linearly; a saddle (two wet corners facing each other) is joined through the middle when
the square's mean is below the level. The raster is padded by a copy of its edge cells, so
water running off the raster reaches its edge, and by a dry frame, so every contour closes; the
result is clipped to the raster's extent. Cells without data are dry, their edge half-way to the
water.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Tuple

import numpy as np
import shapely
from scipy import ndimage
from shapely.strtree import STRtree

from .units import places_text


def filled_elevation(elevation: np.ndarray, level: float) -> np.ndarray:
    """``elevation (rows, cols)`` with its NaN cells given a dry value mirrored across the level
    from the nearest cell with data (so the contour between them lies half-way)."""
    missing = ~np.isfinite(elevation)
    if not missing.any():
        return elevation
    _, (r, c) = ndimage.distance_transform_edt(missing, return_indices=True)
    out = elevation.copy()
    out[missing] = level + np.abs(level - elevation[r[missing], c[missing]]) + 1e-6
    return out


def off_the_level(elevation: np.ndarray, level: float) -> np.ndarray:
    """``elevation`` with the cells exactly at ``level`` (whole-metre DEMs have many) raised a
    hair: dry, and the contour passes beside their centre, never through it (where the rings
    of four squares would meet)."""
    at = elevation == level
    if not at.any():
        return elevation
    out = elevation.copy()
    out[at] = level + 1e-9 * max(abs(level), 1.0)
    return out


def _crossings(a: np.ndarray, b: np.ndarray, level: float) -> np.ndarray:
    """Where along the edge from values ``a`` to ``b`` the level is crossed (0 at ``a``, 1 at ``b``)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (level - a) / (b - a)
    return np.clip(np.nan_to_num(t, nan=0.5), 0.0, 1.0)


def level_water(elevation: np.ndarray, level: float, x0: float, y0: float, dx: float, dy: float, first_row: int = 0,
                first_col: int = 0):
    """The water of a north-up raster, ``elevation (rows, cols)`` (NaN: no data) below ``level``:
    a shapely (Multi)Polygon in the raster's coordinates (cell ``(r, c)`` centred at ``x0 + (c +
    0.5) dx``, ``y0 - (r + 0.5) dy``), bounded by the level's contour and the raster's edge; empty
    where no cell is below the level. ``first_row``, ``first_col``: where ``elevation`` is a
    window of a larger raster whose origin is ``(x0, y0)``, the window's first cell (its
    coordinates then are those the whole raster's would have, to the last bit)."""
    rows, cols = elevation.shape
    filled = off_the_level(filled_elevation(elevation, level), level)
    dry = float(np.nanmax(filled)) if np.isfinite(filled).any() else level
    frame = max(dry, level) + 1.0
    padded = np.pad(np.pad(filled, 1, mode="edge"), 1, mode="constant", constant_values=frame)
    wet = padded < level
    if not wet.any():
        return shapely.Polygon()
    # Centre of padded cell (i, j): the raster's cell (i - 2, j - 2).
    xs = x0 + (np.arange(padded.shape[1]) + first_col - 1.5) * dx
    ys = y0 - (np.arange(padded.shape[0]) + first_row - 1.5) * dy
    # Crossing points on the horizontal edges (i, j)-(i, j+1) and vertical ones (i, j)-(i+1, j),
    # computed on the crossed edges only.
    def h_point(i, j):
        t = _crossings(padded[i, j], padded[i, j + 1], level)
        return np.column_stack([xs[j] + t * dx, np.broadcast_to(ys[i], np.shape(j))])

    def v_point(i, j):
        t = _crossings(padded[i, j], padded[i + 1, j], level)
        return np.column_stack([np.broadcast_to(xs[j], np.shape(i)), ys[i] - t * dy])

    a, b = wet[:-1, :-1], wet[:-1, 1:]  # top-left, top-right
    c, d = wet[1:, :-1], wet[1:, 1:]  # bottom-left, bottom-right
    top, bottom, left, right = a != b, c != d, a != c, b != d
    crossed = top.astype(np.int8) + bottom + left + right
    segments = []
    pairs = ((top, left), (top, right), (top, bottom), (left, right), (left, bottom), (right, bottom))
    simple = crossed == 2
    for first, second in pairs:
        i, j = np.nonzero(simple & first & second)
        if i.size:
            segments.append((_edge_point(first, top, bottom, left, h_point, v_point, i, j),
                             _edge_point(second, top, bottom, left, h_point, v_point, i, j)))
    i, j = np.nonzero(crossed == 4)  # saddles
    if i.size:
        mean_wet = (padded[i, j] + padded[i, j + 1] + padded[i + 1, j] + padded[i + 1, j + 1]) / 4.0 < level
        corner_wet = a[i, j]  # a and d alike, b and c the other
        # The corners that are cut off are those whose kind differs from the middle's.
        cut_ad = mean_wet != corner_wet  # a and d cut off: top-left and bottom-right
        t_, b_, l_, r_ = h_point(i, j), h_point(i + 1, j), v_point(i, j), v_point(i, j + 1)
        segments.append((np.where(cut_ad[:, None], t_, t_), np.where(cut_ad[:, None], l_, r_)))
        segments.append((np.where(cut_ad[:, None], r_, l_), np.where(cut_ad[:, None], b_, b_)))
    starts = np.concatenate([s for s, _ in segments])
    ends = np.concatenate([e for _, e in segments])
    lines = shapely.linestrings(np.stack([starts, ends], axis=1))
    merged = shapely.line_merge(shapely.multilinestrings(lines))
    rings = shapely.get_parts(merged)
    rings = rings[shapely.is_closed(rings)]  # every contour closes inside the dry frame
    if rings.size == 0:
        return shapely.Polygon()
    extent = (x0 + first_col * dx, y0 - (first_row + rows) * dy, x0 + (first_col + cols) * dx, y0 - first_row * dy)
    return _assembled(rings, padded, level, xs[0], ys[0], dx, dy, extent)


def _assembled(rings: np.ndarray, values: np.ndarray, level: float, x_first: float, y_first: float, dx: float,
               dy: float, extent: tuple):
    """The water bounded by the closed contour ``rings`` (shapely LineStrings, disjoint) inside
    the rectangle ``extent`` (xmin, ymin, xmax, ymax): a ring with water just inside it is the
    exterior of a part, one with land just inside it a hole of the smallest part round it."""
    coords, index = shapely.get_coordinates(rings, return_index=True)
    linear = shapely.linearrings(coords, indices=index)
    shells = shapely.polygons(linear)
    # Whether water lies inside a ring: is the wet end of the grid edge its first vertex lies on
    # inside it? (A point-in-polygon test is exact; the bilinear surface's own level curve
    # strays from the straight segments, so a point beside one can be on either side.)
    wet_end = _wet_end_of_edge(coords[np.searchsorted(index, np.arange(rings.size))], values < level,
                               x_first, y_first, dx, dy)
    wet = shapely.contains_xy(shells, wet_end[:, 0], wet_end[:, 1])
    exteriors, holes = shells[wet], shells[~wet]
    if exteriors.size == 0:
        return shapely.Polygon()
    owner = np.full(holes.size, -1)
    if holes.size:
        hole_points = shapely.points(shapely.get_coordinates(shapely.get_exterior_ring(holes))[
            np.cumsum(np.concatenate([[0], shapely.get_num_coordinates(holes)[:-1]]))])
        candidate_hole, candidate_shell = STRtree(exteriors).query(hole_points)  # by bounding box
        inside = np.zeros(candidate_hole.size, dtype=bool)
        by_shell = np.argsort(candidate_shell, kind="stable")
        cuts = np.flatnonzero(np.diff(candidate_shell[by_shell])) + 1
        xy = shapely.get_coordinates(hole_points)
        for group in np.split(by_shell, cuts):  # one prepared test per shell, all its candidates at once
            shell = exteriors[candidate_shell[group[0]]]
            shapely.prepare(shell)
            inside[group] = shapely.contains_xy(shell, xy[candidate_hole[group], 0], xy[candidate_hole[group], 1])
        candidate_hole, candidate_shell = candidate_hole[inside], candidate_shell[inside]
        area = shapely.area(exteriors)
        order = np.lexsort((area[candidate_shell], candidate_hole))  # per hole, the smallest shell first
        candidate_hole, candidate_shell = candidate_hole[order], candidate_shell[order]
        first = np.ones(candidate_hole.size, dtype=bool)
        first[1:] = candidate_hole[1:] != candidate_hole[:-1]
        owner[candidate_hole[first]] = candidate_shell[first]
    # Only the rings that cross the extent's edge are cut by it, each on its own (cutting the
    # whole water, holes and all, costs its every vertex).
    box = shapely.bounds(shells)
    outside = (box[:, 0] < extent[0]) | (box[:, 1] < extent[1]) | (box[:, 2] > extent[2]) | (box[:, 3] > extent[3])
    frame = shapely.box(*extent)
    exterior_outside, hole_outside = outside[wet], outside[~wet]
    parts = []
    by_owner = np.argsort(owner, kind="stable")
    bounds = np.searchsorted(owner[by_owner], np.arange(exteriors.size + 1) - 0.5)
    for k, shell in enumerate(exteriors):
        mine = by_owner[bounds[k]:bounds[k + 1]]
        inner = [holes[h].exterior for h in mine if not hole_outside[h]]
        part = shapely.Polygon(shell.exterior, inner) if inner else shell
        if exterior_outside[k]:
            part = _with_holes(shapely.intersection(shell, frame), inner)
        cut = [holes[h] for h in mine if hole_outside[h]]
        if cut:
            part = shapely.difference(part, shapely.union_all(cut))
        parts.extend(p for p in shapely.get_parts(part) if p.geom_type == "Polygon" and p.area > 0)
    if not parts:
        return shapely.Polygon()
    return shapely.normalize(shapely.multipolygons(parts) if len(parts) > 1 else parts[0])


def _with_holes(pieces, holes: list):
    """The hole-less polygon ``pieces`` (one or several parts) with the rings ``holes`` (each
    inside one of them) put in the part that holds it."""
    parts = [p for p in shapely.get_parts(pieces) if p.geom_type == "Polygon" and p.area > 0]
    if not holes or not parts:
        return shapely.multipolygons(parts) if parts else shapely.Polygon()
    if len(parts) == 1:
        return shapely.Polygon(parts[0].exterior, holes)
    first = np.array([hole.coords[0] for hole in holes])
    held = [[] for _ in parts]
    for k, part in enumerate(parts):
        shapely.prepare(part)
        for h in np.flatnonzero(shapely.contains_xy(part, first[:, 0], first[:, 1])):
            held[k].append(holes[h])
    return shapely.multipolygons([shapely.Polygon(p.exterior, h) for p, h in zip(parts, held)])


def _wet_end_of_edge(points: np.ndarray, wet: np.ndarray, x_first: float, y_first: float, dx: float,
                     dy: float) -> np.ndarray:
    """``(k, 2)``: for crossing ``points (k, 2)`` of the contour (each on a grid edge between two
    cell centres, one ``wet``), that wet centre. A point on a horizontal edge has a centre row's
    y exactly; else it has a centre column's x."""
    rows, cols = wet.shape
    fr = (y_first - points[:, 1]) / dy
    fc = (points[:, 0] - x_first) / dx
    r, c = np.rint(fr).astype(np.int64), np.rint(fc).astype(np.int64)
    horizontal = np.isclose(fr, r, rtol=0.0, atol=1e-9)
    r0 = np.where(horizontal, r, np.floor(fr).astype(np.int64)).clip(0, rows - 1)
    c0 = np.where(horizontal, np.floor(fc).astype(np.int64), c).clip(0, cols - 1)
    r1 = np.where(horizontal, r0, r0 + 1).clip(0, rows - 1)
    c1 = np.where(horizontal, c0 + 1, c0).clip(0, cols - 1)
    first_wet = wet[r0, c0]
    r_wet, c_wet = np.where(first_wet, r0, r1), np.where(first_wet, c0, c1)
    return np.column_stack([x_first + c_wet * dx, y_first - r_wet * dy])


def _edge_point(which, top, bottom, left, h_point, v_point, i, j):
    """The crossing point on the edge ``which`` (one of the four edge masks) of squares ``(i, j)``."""
    if which is top:
        return h_point(i, j)
    if which is bottom:
        return h_point(i + 1, j)
    if which is left:
        return v_point(i, j)
    return v_point(i, j + 1)


KEEP_CHOICES = ("all", "largest", "edge")
SMALL_WATER = "in a water body smaller than MIN_AREA cells"
NOT_LARGEST = "in a water body other than the largest (KEEP=1: the largest only)"
OFF_THE_EDGE = "in a water body that does not reach the raster's edge (KEEP=2: the water open to the edge)"
KEPT_REASON = {"all": SMALL_WATER, "largest": NOT_LARGEST, "edge": OFF_THE_EDGE}


@dataclass(frozen=True)
class LevelWater:
    """The water of a raster below a level, as a mesh is made of it. ``polygon``: the water
    (shapely, the raster's CRS; None from :func:`.raster.wet_mask`, whose cells are traced
    after); ``wet (rows, cols)``: the cells whose centre is in it (the cells meshed);
    ``values``: the raster's values, those of the cells in the islands meshed over and of the
    cells without data in the water given the nearest wet cell's; ``dropped``: flat indices of
    the wet cells of the water bodies left out, for ``dropped_reason``; ``notes``: what was
    meshed, left out or meshed over, for the log."""

    polygon: object
    wet: np.ndarray
    values: np.ndarray
    dropped: np.ndarray
    dropped_reason: str
    notes: Tuple[str, ...]


def kept_bodies(areas: np.ndarray, on_edge: np.ndarray, min_water: float, keep: str) -> np.ndarray:
    """``(b,) bool``: which water bodies of ``areas (b,)`` (``on_edge``: reaching the raster's
    edge) are meshed: those of at least ``min_water``, and of them the largest only (``keep``
    "largest") or those reaching the edge ("edge")."""
    if keep not in KEEP_CHOICES:
        raise ValueError(f"unknown choice of water bodies {keep!r}; choose one of {', '.join(KEEP_CHOICES)}")
    kept = areas >= min_water
    if keep == "largest" and areas.size:
        kept = np.arange(areas.size) == int(np.argmax(areas))
    elif keep == "edge":
        kept &= on_edge
        if not kept.any():
            raise ValueError("no water body reaches the raster's edge (KEEP=2); choose KEEP=0 or 1, or check "
                             "SHORELINE_LEVEL")
    return kept


def water_bodies(water, extent: tuple, cell_area: float, min_water_cells: float = 4, min_island_cells: float = 4,
                 keep: str = "all", area_scale: float = 1.0):
    """``(polygon, lost, filled, notes)``: the water polygon ``water`` of a raster whose cells
    (of ``cell_area``) cover ``extent`` (xmin, ymin, xmax, ymax) without its water bodies under
    ``min_water_cells`` cells (and others, by ``keep``: see :func:`kept_bodies`): ``lost``, and
    with its islands under ``min_island_cells`` cells meshed over: ``filled`` (lists of shapely
    polygons); ``notes`` for the log (``area_scale``: square metres per square unit)."""
    parts = list(shapely.get_parts(water))
    box = shapely.bounds(np.array(parts, dtype=object)) if parts else np.zeros((0, 4))
    margin = 1e-6 * math.sqrt(cell_area)
    on_edge = ((box[:, 0] <= extent[0] + margin) | (box[:, 1] <= extent[1] + margin) | (box[:, 2] >= extent[2] - margin)
               | (box[:, 3] >= extent[3] - margin))
    areas = np.array([p.area for p in parts])
    kept_mask = kept_bodies(areas, on_edge, min_water_cells * cell_area, keep)
    notes = []
    lost = [parts[k] for k in np.flatnonzero(~kept_mask)]
    if lost:
        why = {"all": f"smaller than {min_water_cells:g} cells left out (MIN_AREA)",
               "largest": "left out (KEEP=1: the largest only)",
               "edge": "left out (KEEP=2: only those reaching the raster's edge, or smaller than MIN_AREA)"}[keep]
        notes.append(places_text("water body", "water bodies", [area_scale * p.area for p in lost],
                                 [_place(p) for p in lost], why))
    kept, filled = [], []
    kept_points = shapely.points([_place(p) for p, k in zip(parts, kept_mask) if k])  # in its water, with its holes
    for part in (p for p, k in zip(parts, kept_mask) if k):
        holes = []
        for ring in part.interiors:
            hole = shapely.Polygon(ring)
            if hole.area < min_island_cells * cell_area:
                filled.append(hole)
            else:
                holes.append(ring)
        kept.append(shapely.Polygon(part.exterior, holes))
    if filled:  # a pond on an island meshed over is in the water round it now
        on_filled = STRtree(filled).query(kept_points, predicate="within")[0]
        kept = [p for k, p in enumerate(kept) if k not in set(on_filled.tolist())]
    if not kept:
        raise ValueError("no water is left in the raster after the small water bodies were left out; lower MIN_AREA")
    open_islands = sum(len(p.interiors) for p in kept)
    notes.insert(0, f"{len(kept)} water {'body' if len(kept) == 1 else 'bodies'} meshed, {open_islands} "
                    f"{'island' if open_islands == 1 else 'islands'} open in {'it' if len(kept) == 1 else 'them'}")
    if filled:
        notes.append(places_text("island", "islands", [area_scale * h.area for h in filled],
                                 [_place(h) for h in filled],
                                 f"smaller than {min_island_cells:g} cells meshed over (MIN_ISLAND)"))
    polygon = shapely.multipolygons(kept) if len(kept) > 1 else kept[0]
    return polygon, lost, filled, notes


def contour_water(values: np.ndarray, elevation: np.ndarray, level: float, x0: float, y0: float, dx: float,
                  dy: float, min_water_cells: float = 4, min_island_cells: float = 4, keep: str = "all",
                  area_scale: float = 1.0) -> LevelWater:
    """The :class:`LevelWater` of a raster (``values (rows, cols)`` as given, ``elevation`` the
    bed from them, NaN without data) below ``level``: the level's contour (:func:`level_water`),
    without its water bodies under ``min_water_cells`` cells (and others, by ``keep``: see
    :func:`kept_bodies`) and with its islands under ``min_island_cells`` cells meshed over.
    ``area_scale``: square metres per square unit of the raster's CRS, for the log."""
    water = level_water(elevation, level, x0, y0, dx, dy)
    rows, cols = values.shape
    extent = (x0, y0 - rows * dy, x0 + cols * dx, y0)
    polygon, lost, filled, notes = water_bodies(water, extent, dx * dy, min_water_cells, min_island_cells, keep,
                                                area_scale)
    # Every centre below the level lies inside the contour and every other outside it (marching
    # squares never cuts a corner off its own side), so only the parts left out and the islands
    # meshed over need a point-in-polygon test, on the cells of their bounding boxes.
    was_wet = np.isfinite(elevation) & (elevation < level)
    inside = was_wet.copy()
    for part in lost:
        _mark_cells(inside, part, False, x0, y0, dx, dy)
    for hole in filled:
        _mark_cells(inside, hole, True, x0, y0, dx, dy)
    dropped = np.flatnonzero((was_wet & ~inside).ravel())
    out = values.copy()
    stand_in = inside & ~was_wet  # cells of islands meshed over, and cells without data in the water
    if stand_in.any():
        _, (nr, nc) = ndimage.distance_transform_edt(~(inside & was_wet), return_indices=True)
        out[stand_in] = values[nr[stand_in], nc[stand_in]]
    return LevelWater(polygon=shapely.normalize(polygon), wet=inside, values=out, dropped=dropped,
                      dropped_reason=KEPT_REASON[keep], notes=tuple(notes))


def _mark_cells(cells: np.ndarray, polygon, value: bool, x0: float, y0: float, dx: float, dy: float) -> None:
    """Set ``cells (rows, cols)`` to ``value`` where their centre lies in ``polygon``."""
    rows, cols = cells.shape
    west, south, east, north = polygon.bounds
    c0, c1 = max(int(np.floor((west - x0) / dx - 0.5)), 0), min(int(np.ceil((east - x0) / dx - 0.5)) + 1, cols)
    r0, r1 = max(int(np.floor((y0 - north) / dy - 0.5)), 0), min(int(np.ceil((y0 - south) / dy - 0.5)) + 1, rows)
    if c0 >= c1 or r0 >= r1:
        return
    r, c = np.mgrid[r0:r1, c0:c1]
    shapely.prepare(polygon)
    hit = shapely.contains_xy(polygon, x0 + (c + 0.5) * dx, y0 - (r + 0.5) * dy)
    cells[r[hit], c[hit]] = value


def _place(polygon) -> Tuple[float, float]:
    point = polygon.representative_point()
    return float(point.x), float(point.y)
