"""The water domain of a model-ready mesh: the detected (or given) boundary without the water
too narrow or too small for the elements asked for (and without the necks the opening leaves),
its rings resampled at the local size with a vertex at the tip of every cape or spike of land
and at any corner of land that a chord would cut off."""

from __future__ import annotations

import bisect
import math
from typing import List, Sequence, Tuple

import numpy as np
import shapely

from ..shoreline import check_lines, noded_lines, polygonal, resample_polyline, z_along
from .sizing import SizeField, ring_arrays

MIN_PART_ELEMENTS = 4.0  # an island or water body smaller than this many elements (h^2 each) is left out
SAMPLES_PER_ELEMENT = 8  # how finely the size is read along a ring before its vertices are placed
MIN_RING_VERTICES = 4
OPENING_RADIUS = 0.35  # of the minimum size: water narrower than 0.7 minimum sizes is left out
MAX_REPAIRS = 30  # rounds of splitting chords that cross, before a ring keeps its own vertices
LAND_SPIKE = 120.0  # degrees: a cape or spike of land into the water sharper than this gets a ring vertex at its tip
LAND_CORNER = 0.2  # of a chord: where the ring behind it reaches further than this past it (land meshed), a vertex goes there
LAND_CORNER_APART = 0.25  # of a chord along the ring: ... unless that point is this close to one of its ends,
LAND_CORNER_SHORTEST = 0.35  # of the element size: or an edge to it would be shorter (a thin element on it),
LAND_CORNER_CENTROID = 0.25  # or the centroid of an element on the chord (this far off its middle) would be on water,
LAND_CORNER_WATER_ANGLE = 60.0  # degrees: or it would leave the water a corner sharper than this at the chord's ends
NECK_WIDTH = 1.0  # of the opening radius: a neck the opening left narrower than this is cut
NECK_SHORE_APART = 4.0  # of the opening radius: shore points this far apart along the ring can face across a neck


def _parts(domain) -> list:
    return [g for g in getattr(domain, "geoms", [domain]) if not g.is_empty]


def _described(kind: str, plural: str, areas: Sequence[float], places: Sequence[Tuple[float, float]], why: str) -> str:
    largest = int(np.argmax(areas))
    x, y = places[largest]
    return (f"{len(areas)} {kind if len(areas) == 1 else plural} {why} ({sum(areas):.0f} m2 in all; the largest, "
            f"{areas[largest]:.0f} m2, at {x:.0f}, {y:.0f})")


def open_domain(domain, min_size: float) -> Tuple[object, List[str]]:
    """``(polygon, notes)``: ``domain`` without the water narrower than 2 * OPENING_RADIUS
    minimum sizes (a morphological opening by a disk of that radius: too narrow for elements of
    about the minimum size; a radius under half the size keeps the mesh's shore within half an
    element of the detected one), and cut across the necks the opening leaves
    (:func:`_cut_necks`); the notes say how much was left out. Its soundings still feed
    the depths."""
    radius = OPENING_RADIUS * min_size
    opened = polygonal(shapely.make_valid(domain.buffer(-radius).buffer(radius)))
    lost = float(domain.area - shapely.area(shapely.intersection(domain, opened)))
    notes = []
    if lost > 1e-6 * domain.area:
        notes.append(f"{lost:.0f} m2 of water narrower than {2 * radius:g} m ({2 * OPENING_RADIUS:g} times the "
                     f"minimum element size, {min_size:g} m) left out "
                     f"({100 * lost / domain.area:.2f}% of the domain)")
    if opened.is_empty:
        raise ValueError(f"all the water is narrower than {2 * radius:g} m ({2 * OPENING_RADIUS:g} times the minimum "
                         f"element size, {min_size:g} m); give a smaller MIN_SIZE (or ELEMENT_SIZE)")
    opened, necks = _cut_necks(opened, radius)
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
    for part in _parts(domain):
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
    places = [(float(c.x), float(c.y)) for c in shapely.centroid(np.asarray(_parts(cut), dtype=object))]
    return kept, sorted(places)


def drop_small_parts(domain, size: SizeField) -> Tuple[object, List[str]]:
    """``(polygon, notes)``: ``domain`` without the water bodies smaller than MIN_PART_ELEMENTS
    elements and with the islands that small meshed over; the notes count them."""
    notes = []
    kept, lost, lost_at, filled, filled_at = [], [], [], [], []
    for part in _parts(domain):
        h = float(np.median(size.at(np.asarray(part.exterior.coords)[:, :2])))
        if part.area < MIN_PART_ELEMENTS * h * h:
            c = part.representative_point()
            lost.append(part.area)
            lost_at.append((c.x, c.y))
            continue
        holes = []
        for ring in part.interiors:
            hole = shapely.Polygon(ring)
            hh = float(np.median(size.at(np.asarray(ring.coords)[:, :2])))
            if hole.area < MIN_PART_ELEMENTS * hh * hh:
                c = hole.representative_point()
                filled.append(hole.area)
                filled_at.append((c.x, c.y))
            else:
                holes.append(ring)
        kept.append(shapely.Polygon(part.exterior, holes))
    if lost:
        notes.append(_described("water body", "water bodies", lost, lost_at,
                                f"smaller than {MIN_PART_ELEMENTS:g} elements left out"))
    if filled:
        notes.append(_described("island", "islands", filled, filled_at,
                                f"smaller than {MIN_PART_ELEMENTS:g} elements meshed over"))
    if not kept:
        raise ValueError("no part of the water domain is big enough for a few elements of the chosen size; "
                         "give a smaller ELEMENT_SIZE (or MIN_SIZE)")
    return (kept[0] if len(kept) == 1 else shapely.MultiPolygon(kept)), notes


def _placed(coords: np.ndarray, size: SizeField, water_on_left: bool = True) -> Tuple[np.ndarray, np.ndarray]:
    """``(positions (k,), along (p + 1,))``: arc lengths of vertices along the closed ring
    ``coords (p + 1, 2)`` spaced by the local element size (uniformly in integral ds / h), with
    one at the tip of every cape or spike of land into the water (:func:`_land_spikes`), and the arc
    length of each of its own vertices."""
    along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(coords, axis=0).T))])
    perimeter = float(along[-1])
    h_min = float(size.values.min())
    count = min(max(int(math.ceil(perimeter / (h_min / SAMPLES_PER_ELEMENT))), 16), 4_000_000)
    s = np.linspace(0.0, perimeter, count)
    inverse = 1.0 / size.at(_at(coords, along, s))
    elements = np.concatenate([[0.0], np.cumsum(0.5 * (inverse[1:] + inverse[:-1]) * np.diff(s))])
    total = max(int(round(float(elements[-1]))), MIN_RING_VERTICES)
    tips = _land_spikes(coords, along, size, water_on_left)
    if tips.size == 0 or total < 2 * tips.size:
        placed = np.interp(np.arange(total) * (float(elements[-1]) / total), elements, s)
        return _onto_land_corners(coords, along, placed, size, water_on_left), along
    # Each stretch between two tips gets its own whole number of elements, so a vertex sits on
    # every tip: a chord across a cape covers land, and across a thin spike's tip it would join
    # its two sides across the land with a sliver, at any element size.
    at_tips = np.interp(tips, s, elements)
    ends = np.append(at_tips[1:], at_tips[0] + float(elements[-1]))
    positions = []
    for start, end in zip(at_tips, ends):
        pieces = max(int(round(end - start)), 1)
        positions.append(start + np.arange(pieces) * ((end - start) / pieces))
    placed = np.concatenate(positions) % float(elements[-1])
    return _onto_land_corners(coords, along, np.sort(np.interp(placed, elements, s)), size, water_on_left), along


def _onto_land_corners(coords: np.ndarray, along: np.ndarray, placed: np.ndarray, size: SizeField,
                       water_on_left: bool, rounds: int = 3) -> np.ndarray:
    """``(k',)``: the sorted arc lengths ``placed (k,)`` along the closed ring ``coords (p + 1, 2)``
    plus, for each chord between two of them past which the ring behind it reaches more than
    LAND_CORNER of its length (the land between them would be meshed) far enough to hold the
    centroid of the element on the chord, the ring vertex that reaches furthest, unless it is
    within LAND_CORNER_APART of the chord's ends or would spoil the elements there
    (:func:`_corner_keeps_shape`; ``size`` the element sizes). The case: the blunt end of a levee
    or strip of land, two corners under half an element apart, of which the tips rule keeps one;
    the chord from it past the other would cover land with an element."""
    vertices, s = coords[:-1], along[:-1]
    perimeter = float(along[-1])
    for _ in range(rounds):
        if placed.size < 3:
            return placed
        chord = np.searchsorted(placed, s, side="right") - 1  # the chord each ring vertex lies behind
        chord[chord < 0] = placed.size - 1  # before the first placed vertex: the closing chord
        start_s = placed[chord]
        end_s = np.append(placed[1:], placed[0] + perimeter)[chord]
        offset = np.mod(s - start_s, perimeter)
        start, end = _at(coords, along, start_s), _at(coords, along, end_s % perimeter)
        direction = end - start
        length = np.hypot(*direction.T)
        cross = direction[:, 0] * (vertices[:, 1] - start[:, 1]) - direction[:, 1] * (vertices[:, 0] - start[:, 0])
        # On the water's side of the chord, the ring behind it has land on the mesh's side.
        land_in = (cross if water_on_left else -cross) / np.maximum(length, 1e-300)
        span = np.mod(end_s - start_s, perimeter)
        eligible = ((land_in > LAND_CORNER * length) & (offset > LAND_CORNER_APART * span)
                    & (span - offset > LAND_CORNER_APART * span))
        if not eligible.any():
            return placed
        rows = np.flatnonzero(eligible)
        rows = rows[np.lexsort((-land_in[rows], chord[rows]))]  # the furthest first on each chord
        first = np.ones(rows.size, dtype=bool)
        first[1:] = chord[rows[1:]] != chord[rows[:-1]]
        rows = rows[first]
        rows = rows[_corner_keeps_shape(_at(coords, along, placed), chord[rows], vertices[rows],
                                        LAND_CORNER_SHORTEST * size.at(vertices[rows]), water_on_left)]
        by_chord = np.lexsort((offset, chord))  # the ring vertices behind each chord, in order along it
        bounds = np.searchsorted(chord[by_chord], [chord[rows], chord[rows] + 1])
        added = [s[k] for k, lo, hi in zip(rows, *bounds)
                 if _element_on_land(vertices[by_chord[lo:hi]], start[k], end[k], water_on_left)]
        if not added:
            return placed
        placed = np.sort(np.concatenate([placed, added]))
    return placed


def _corner_keeps_shape(points: np.ndarray, chords: np.ndarray, corners: np.ndarray, shortest: np.ndarray,
                        water_on_left: bool) -> np.ndarray:
    """``(c,) bool``: for each chord ``chords (c,)`` between ring vertices ``points (k, 2)`` (chord
    j from vertex j to j + 1), whether a vertex at ``corners (c, 2)`` leaves both new edges at
    least ``shortest (c,)`` long and the water's angle at the chord's two ends at
    least LAND_CORNER_WATER_ANGLE (at a cove's corner, or a raster's stair step, a vertex into the
    water beside it would make a sharp corner of water, and thin elements there)."""
    k = points.shape[0]
    before, start, end, after = (points[(chords + step) % k] for step in (-1, 0, 1, 2))
    apart = (np.hypot(*(corners - start).T) >= shortest) & (np.hypot(*(corners - end).T) >= shortest)
    return (apart & (_water_angle(before - start, corners - start, water_on_left) >= LAND_CORNER_WATER_ANGLE)
            & (_water_angle(corners - end, after - end, water_on_left) >= LAND_CORNER_WATER_ANGLE))


def _water_angle(behind: np.ndarray, ahead: np.ndarray, water_on_left: bool) -> np.ndarray:
    """``(n,)`` degrees in [0, 360): the water's angle at ring vertices, from ``behind (n, 2)``
    and ``ahead (n, 2)``, the vectors from each vertex to the ring behind and ahead of it."""
    turn = np.degrees(np.arctan2(behind[:, 0] * ahead[:, 1] - behind[:, 1] * ahead[:, 0], (behind * ahead).sum(axis=1)))
    # ``turn`` is the counter-clockwise angle from the ring behind to the ring ahead; the water on
    # the left spans the other way round, from ahead back to behind.
    return np.mod(-turn if water_on_left else turn, 360.0)


def _element_on_land(behind: np.ndarray, start: np.ndarray, end: np.ndarray, water_on_left: bool) -> bool:
    """Whether the centroid of an element on the chord ``start``-``end`` (LAND_CORNER_CENTROID
    of its length off its middle, on the water's side) lies in the land between the chord and
    the ring vertices ``behind (b, 2)`` it, in order."""
    direction = end - start
    normal = np.array([-direction[1], direction[0]]) if water_on_left else np.array([direction[1], -direction[0]])
    centroid = 0.5 * (start + end) + LAND_CORNER_CENTROID * normal
    cut_off = shapely.Polygon(np.vstack([start, behind, end]))
    if not cut_off.is_valid:
        cut_off = shapely.make_valid(cut_off)
    return bool(shapely.contains_xy(cut_off, *centroid))


def _land_spikes(coords: np.ndarray, along: np.ndarray, size: SizeField, water_on_left: bool) -> np.ndarray:
    """``(t,)``: arc lengths of the ring's vertices at the tip of a cape or spike of land into the
    water: the water's angle between the ring half an element before and after the vertex over
    360 - LAND_SPIKE degrees, the sharpest within half an element along the ring. ``coords
    (p + 1, 2)`` closed, ``along (p + 1,)`` their arc lengths."""
    vertices, s = coords[:-1], along[:-1]
    perimeter = float(along[-1])
    reach = 0.5 * size.at(vertices)
    if perimeter < 4.0 * float(reach.min()):
        return np.empty(0)
    before = _at(coords, along, (s - reach) % perimeter) - vertices
    after = _at(coords, along, (s + reach) % perimeter) - vertices
    water = _water_angle(before, after, water_on_left)
    candidates = np.flatnonzero(water > 360.0 - LAND_SPIKE)
    tips: List[float] = []  # sorted, so only a candidate's neighbours along the ring (and the two ends) can be near it
    for k in candidates[np.argsort(-water[candidates], kind="stable")]:
        at = bisect.bisect(tips, s[k])
        nearby = {tips[j] for j in (at - 1, at, 0, -1) if -len(tips) <= j < len(tips)}
        if all(min(abs(s[k] - t), perimeter - abs(s[k] - t)) > reach[k] for t in nearby):
            bisect.insort(tips, float(s[k]))
    return np.asarray(tips)


def _at(coords: np.ndarray, along: np.ndarray, s: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(s, along, coords[:, 0]), np.interp(s, along, coords[:, 1])])


def _crossing_chords(rings: List[np.ndarray]) -> List[np.ndarray]:
    """Per ring, ``(c,) bool`` over its chords: those that cross or touch a chord other than
    their two neighbours (of any ring of the same polygon)."""
    chords, owner, index = [], [], []
    for r, ring in enumerate(rings):
        closed = np.vstack([ring, ring[:1]])
        chords.append(np.stack([closed[:-1], closed[1:]], axis=1))
        owner.append(np.full(ring.shape[0], r))
        index.append(np.arange(ring.shape[0]))
    segments = shapely.linestrings(np.concatenate(chords))
    owner, index = np.concatenate(owner), np.concatenate(index)
    tree = shapely.STRtree(segments)
    a, b = tree.query(segments, predicate="intersects")
    size = np.array([ring.shape[0] for ring in rings])[owner[a]]
    step = (index[a] - index[b]) % np.maximum(size, 1)
    neighbours = (owner[a] == owner[b]) & ((step == 0) | (step == 1) | (step == size - 1))
    bad = np.zeros(segments.size, dtype=bool)
    bad[a[~neighbours]] = True
    offsets = np.cumsum([0] + [ring.shape[0] for ring in rings])
    return [bad[offsets[r]:offsets[r + 1]] for r in range(len(rings))]


def resample_polygon(part, size: SizeField) -> Tuple[object, bool]:
    """``(polygon, resampled)``: ``part`` with each ring resampled at the local element size,
    every vertex on the ring. Where two chords cross (two shores closer than an element), the
    chords are split at their middle along the ring until none does; a part that will not come
    right keeps its own vertices (``resampled`` False)."""
    rings = [np.asarray(part.exterior.coords)[:, :2]] + [np.asarray(r.coords)[:, :2] for r in part.interiors]
    # The water is on the left of a counter-clockwise exterior and of a clockwise interior ring.
    placed = [_placed(coords, size, water_on_left=(shapely.LinearRing(coords).is_ccw == (r == 0)))
              for r, coords in enumerate(rings)]
    positions = [p for p, _ in placed]
    for _ in range(MAX_REPAIRS):
        points = [_at(coords, along, s) for coords, (_, along), s in zip(rings, placed, positions)]
        bad = _crossing_chords(points)
        if not any(b.any() for b in bad):
            polygon = shapely.Polygon(points[0], points[1:])
            if polygon.is_valid:
                return polygon, True
            break
        for r, flags in enumerate(bad):
            if flags.any():
                s = positions[r]
                perimeter = placed[r][1][-1]
                ends = np.append(s[1:], perimeter)
                positions[r] = np.sort(np.concatenate([s, 0.5 * (s[flags] + ends[flags])]))
    return shapely.Polygon(rings[0], rings[1:]), False


def resample_domain(domain, size: SizeField) -> Tuple[object, List[str]]:
    """``(polygon, notes)``: every part of ``domain`` resampled (:func:`resample_polygon`)."""
    parts, notes = [], []
    for part in _parts(domain):
        polygon, resampled = resample_polygon(part, size)
        if not resampled:
            c = part.representative_point()
            notes.append(f"the rings round ({c.x:.0f}, {c.y:.0f}) would cross when resampled at the element size; "
                         "they keep their own vertices")
        parts.append(polygon)
    return (parts[0] if len(parts) == 1 else shapely.MultiPolygon(parts)), notes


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


__all__ = ["drop_small_parts", "embedded_lines", "fit", "open_domain", "resample_domain", "resample_polygon", "ring_arrays"]
