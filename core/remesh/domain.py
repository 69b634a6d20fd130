"""The water domain of a model-ready mesh: the detected (or given) boundary without the water
too narrow or too small for the elements asked for (and without the necks the opening leaves),
and the breaklines embedded in it. Its rings are resampled at the local size in :mod:`.rings`."""

from __future__ import annotations

from typing import List, Optional, Tuple

import numpy as np
import shapely

from ..progress import Progress, as_progress
from ..shoreline import check_lines, noded_lines, polygon_parts, polygonal, resample_polyline, z_along
from ..units import area_text, places_text
from .sizing import SizeField

SAMPLES_PER_ELEMENT = 8  # how finely the size is read along a ring before its vertices are placed
MIN_PART_ELEMENTS = 4.0  # an island or water body smaller than this many elements (h^2 each) is left out
OPENING_RADIUS = 0.35  # of the minimum size: water narrower than 0.7 minimum sizes is left out
NECK_WIDTH = 1.0  # of the opening radius: a neck the opening left narrower than this is cut
NECK_SHORE_APART = 4.0  # of the opening radius: shore points this far apart along the ring can face across a neck


def open_domain(domain, min_size: float, progress: Optional[Progress] = None) -> Tuple[object, List[str]]:
    """``(polygon, notes)``: ``domain`` without the water narrower than 2 * OPENING_RADIUS
    minimum sizes (a morphological opening by a disk of that radius: too narrow for elements of
    about the minimum size; a radius under half the size keeps the mesh's shore within half an
    element of the detected one), and cut across the necks the opening leaves
    (:func:`_cut_necks`); the notes say how much was left out. Its soundings still feed
    the depths."""
    progress = as_progress(progress)
    radius = OPENING_RADIUS * min_size
    eroded = progress.step(0.0, 0.4).during(domain.buffer, -radius)
    opened = progress.step(0.4, 0.7).during(lambda: polygonal(shapely.make_valid(eroded.buffer(radius))))
    lost = float(domain.area - shapely.area(progress.step(0.7, 0.75).during(shapely.intersection, domain, opened)))
    notes = []
    if lost > 1e-6 * domain.area:
        notes.append(f"{area_text(lost)} of water narrower than {2 * radius:g} m ({2 * OPENING_RADIUS:g} times the "
                     f"minimum element size, {min_size:g} m) left out "
                     f"({100 * lost / domain.area:.2f}% of the domain)")
    if opened.is_empty:
        raise ValueError(f"all the water is narrower than {2 * radius:g} m ({2 * OPENING_RADIUS:g} times the minimum "
                         f"element size, {min_size:g} m); give a smaller MIN_SIZE (or ELEMENT_SIZE)")
    opened, necks = progress.step(0.75, 0.95).during(_cut_necks, opened, radius)
    if necks:
        x, y = necks[0]
        notes.append(f"{len(necks)} neck{'s' if len(necks) > 1 else ''} of water narrower than {NECK_WIDTH * radius:g} m "
                     f"cut, where the opening left two parts touching (the first at {x:.0f}, {y:.0f})")
    return polygonal(shapely.intersection(opened, domain)), notes  # where they touch, an overlay adds lines


def _cut_necks(domain, radius: float) -> Tuple[object, List[Tuple[float, float]]]:
    """``(polygon, places)``: ``domain`` cut across its necks narrower than NECK_WIDTH * ``radius``.
    An opening by a disk of ``radius`` leaves such necks wherever two of its disks just overlap
    (two parts of the water nearly touching): any width down to zero, which the shore's
    vertices on both sides would turn into slivers. Found among points every ``radius`` / 2
    along the rings: pairs closer than the neck width, far apart along the shore, whose middle
    is in the water; each is cut out with the water within ``radius`` of it."""
    from scipy.spatial import cKDTree

    width = NECK_WIDTH * radius
    cuts = []
    for part in polygon_parts(domain):
        points, ring_of, along, perimeter = [], [], [], []
        for r, ring in enumerate([part.exterior, *part.interiors]):
            coords = np.asarray(shapely.segmentize(ring, 0.5 * radius).coords)[:-1, :2]
            step = np.hypot(*np.diff(np.vstack([coords, coords[:1]]), axis=0).T)
            points.append(coords)
            ring_of.append(np.full(coords.shape[0], r))
            along.append(np.concatenate([[0.0], np.cumsum(step[:-1])]))
            perimeter.append(np.full(coords.shape[0], step.sum()))
        points, ring_of = np.vstack(points), np.concatenate(ring_of)
        along, perimeter = np.concatenate(along), np.concatenate(perimeter)
        pairs = cKDTree(points).query_pairs(width, output_type="ndarray")
        if pairs.shape[0] == 0:
            continue
        a, b = pairs[:, 0], pairs[:, 1]
        apart = np.abs(along[a] - along[b])
        apart = np.minimum(apart, perimeter[a] - apart)
        far = (ring_of[a] != ring_of[b]) | (apart > NECK_SHORE_APART * radius)
        a, b = a[far], b[far]
        middle = 0.5 * (points[a] + points[b])
        wet = shapely.contains_xy(part, middle[:, 0], middle[:, 1])
        if not wet.any():
            continue
        cuts.append(shapely.buffer(shapely.linestrings(np.stack([points[a[wet]], points[b[wet]]], axis=1)), radius))
    if not cuts:
        return domain, []
    cut = shapely.union_all(np.concatenate(cuts))
    kept = polygonal(shapely.make_valid(shapely.difference(domain, cut)))
    places = [(float(c.x), float(c.y)) for c in shapely.centroid(np.asarray(polygon_parts(cut), dtype=object))]
    return kept, sorted(places)


def _median_size(size: SizeField, ring) -> float:
    return float(np.median(size.at(np.asarray(ring.coords)[:, :2])))


def islands_meshed_over(domain, size: SizeField) -> Tuple[object, List[str]]:
    """``(polygon, notes)``: ``domain`` with its islands smaller than MIN_PART_ELEMENTS elements
    of ``size`` (the size the water round them would have without them) meshed over."""
    kept, filled, filled_at = [], [], []
    for part in polygon_parts(domain):
        holes = []
        for ring in part.interiors:
            hole = shapely.Polygon(ring)
            if hole.area < MIN_PART_ELEMENTS * _median_size(size, ring) ** 2:
                point = hole.representative_point()
                filled.append(hole.area)
                filled_at.append((point.x, point.y))
            else:
                holes.append(ring)
        kept.append(shapely.Polygon(part.exterior, holes))
    notes = [places_text("island", "islands", filled, filled_at,
                         f"smaller than {MIN_PART_ELEMENTS:g} elements meshed over")] if filled else []
    return (kept[0] if len(kept) == 1 else shapely.MultiPolygon(kept)), notes


def small_water_left_out(domain, size: SizeField) -> Tuple[object, List[str]]:
    """``(polygon, notes)``: ``domain`` without its water bodies smaller than MIN_PART_ELEMENTS
    elements of ``size``."""
    kept, lost, lost_at = [], [], []
    for part in polygon_parts(domain):
        if part.area < MIN_PART_ELEMENTS * _median_size(size, part.exterior) ** 2:
            point = part.representative_point()
            lost.append(part.area)
            lost_at.append((point.x, point.y))
        else:
            kept.append(part)
    if not kept:
        raise ValueError("no part of the water domain is big enough for a few elements of the chosen size; "
                         "give a smaller ELEMENT_SIZE (or MIN_SIZE)")
    notes = [places_text("water body", "water bodies", lost, lost_at,
                         f"smaller than {MIN_PART_ELEMENTS:g} elements left out")] if lost else []
    return (kept[0] if len(kept) == 1 else shapely.MultiPolygon(kept)), notes


def _split_at(line: np.ndarray, points: np.ndarray) -> List[np.ndarray]:
    """``line (k, 3)`` cut at ``points (c, 2)`` (on it): the pieces, each ending exactly on its
    cut points (z from :func:`..shoreline.z_along`)."""
    if points.shape[0] == 0:
        return [line]
    along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(line[:, :2], axis=0).T))])
    where = shapely.line_locate_point(shapely.LineString(line[:, :2]), shapely.points(points))
    order = np.argsort(where)
    ends = np.column_stack([points[order], z_along(line, points[order])])
    pieces, current, vertex = [], [line[0]], 1
    for cut, end in zip(where[order], ends):
        while vertex < line.shape[0] and along[vertex] < cut:
            current.append(line[vertex])
            vertex += 1
        current.append(end)
        pieces.append(np.array(current))
        current = [end]
    current.extend(line[vertex:])
    pieces.append(np.array(current))
    return [p for p in pieces if p.shape[0] >= 2 and float(np.hypot(*np.diff(p[:, :2], axis=0).T).sum()) > 0]


def _snap_ring_vertices(domain, points: np.ndarray) -> Tuple[object, np.ndarray]:
    """``(polygon, snapped (c,) bool)``: ``domain`` with, for each of ``points (c, 2)`` (on its
    boundary), the nearer end of the ring segment it lies on moved onto it (one point per
    vertex; the further end where the nearer is taken), so that a line ending there meets the
    boundary at a node; a move that would spoil the polygon is undone."""
    parts = list(getattr(domain, "geoms", [domain]))
    rings = [[np.asarray(r.coords)[:-1, :2].copy() for r in (p.exterior, *p.interiors)] for p in parts]
    flat = [(pi, ri) for pi, part in enumerate(rings) for ri in range(len(part))]
    snapped = np.zeros(points.shape[0], dtype=bool)
    if points.shape[0] == 0:
        return domain, snapped
    stacked = np.concatenate([rings[pi][ri] for pi, ri in flat])
    following = np.concatenate([np.roll(rings[pi][ri], -1, axis=0) for pi, ri in flat])
    owner = np.concatenate([np.full(rings[pi][ri].shape[0], k) for k, (pi, ri) in enumerate(flat)])
    offsets = np.concatenate([[0], np.cumsum([rings[pi][ri].shape[0] for pi, ri in flat])])
    # Not simply the nearest vertex: across a levee narrower than an element that can be a
    # vertex of the other bank, and moving it onto this bank pinches the water to a point
    # there (Gmsh then never finished meshing).
    segments = shapely.linestrings(np.stack([stacked, following], axis=1))
    segment = shapely.STRtree(segments).query_nearest(shapely.points(points), all_matches=False)[1]
    taken = set()
    for k, start in enumerate(segment.tolist()):
        ring = owner[start]
        pi, ri = flat[ring]
        count = offsets[ring + 1] - offsets[ring]
        ends = [start, offsets[ring] + (start - offsets[ring] + 1) % count]
        ends.sort(key=lambda vertex: float(np.hypot(*(stacked[vertex] - points[k]))))
        for vertex in ends:
            if vertex in taken:
                continue
            index = vertex - offsets[ring]
            before = rings[pi][ri][index].copy()
            rings[pi][ri][index] = points[k]
            if shapely.Polygon(rings[pi][0], rings[pi][1:]).is_valid:
                taken.add(vertex)
                snapped[k] = True
                break
            rings[pi][ri][index] = before
    polygons = [shapely.Polygon(part[0], part[1:]) for part in rings]
    return (polygons[0] if len(polygons) == 1 else shapely.MultiPolygon(polygons)), snapped


def embedded_lines(breaklines, domain, size: SizeField) -> Tuple[object, List[np.ndarray], str]:
    """``(domain, lines, note)``: the breaklines (``(k, 3)``, z NaN where none) as chains of
    element edges for the mesher: noded where they cross, cut where they cross the domain's
    boundary (the nearest boundary vertex of ``domain`` moved onto each crossing, so the line
    ends on a boundary node), the pieces in the water resampled at the local element size
    (their own vertices kept); the note says how much of them is embedded."""
    lines = noded_lines(check_lines(breaklines))
    boundary = shapely.boundary(domain)
    crossings = []
    for line in lines:
        hit = shapely.intersection(shapely.LineString(line[:, :2]), boundary)
        crossings.append(shapely.get_coordinates(hit)[:, :2] if not hit.is_empty else np.zeros((0, 2)))
    everything = np.concatenate(crossings) if crossings else np.zeros((0, 2))
    everything = np.unique(everything, axis=0) if everything.size else everything
    domain, snapped = _snap_ring_vertices(domain, everything)
    shapely.prepare(domain)
    boundary = shapely.boundary(domain)
    shapely.prepare(boundary)
    finest = float(size.values.min()) / SAMPLES_PER_ELEMENT
    pieces: List[np.ndarray] = []
    for line, cut in zip(lines, crossings):
        for piece in _split_at(line, cut):
            middle = shapely.LineString(piece[:, :2]).interpolate(0.5, normalized=True)
            if not shapely.contains(domain, middle):
                continue
            vertices = resample_polyline(piece, size.at, finest)
            points = shapely.points(vertices[:, :2])
            # A vertex within half an element of the boundary (not on it) would make slivers.
            near = shapely.distance(boundary, points) < 0.5 * size.at(vertices[:, :2])
            near[[0, -1]] &= ~shapely.dwithin(boundary, points[[0, -1]], 1e-9 * max(size.values.max(), 1.0))
            keep = ~near
            keep[[0, -1]] = True
            vertices = vertices[keep]
            chords = shapely.linestrings(np.stack([vertices[:-1, :2], vertices[1:, :2]], axis=1))
            inside = shapely.covered_by(chords, domain)
            flags = np.concatenate([[False], inside, [False]]).astype(np.int8)
            starts, stops = np.flatnonzero(np.diff(flags) == 1), np.flatnonzero(np.diff(flags) == -1)
            pieces.extend(vertices[first:last + 1] for first, last in zip(starts, stops))
    total = sum(float(shapely.length(shapely.LineString(line[:, :2]).intersection(domain))) for line in lines)
    embedded = sum(float(shapely.length(shapely.LineString(piece[:, :2]))) for piece in pieces)
    note = (f"breaklines: {embedded:.0f} m of the {total:.0f} m in the water embedded as element edges in "
            f"{len(pieces)} pieces; {int(snapped.sum())} of {snapped.size} shore crossings on a boundary node")
    return domain, pieces, note


def fit(domain, resampled) -> float:
    """The largest distance (m) between the boundaries of ``domain`` and ``resampled``."""
    return float(shapely.hausdorff_distance(shapely.boundary(domain), shapely.boundary(resampled)))


__all__ = ["islands_meshed_over", "small_water_left_out", "embedded_lines", "fit", "open_domain", "polygon_parts"]
