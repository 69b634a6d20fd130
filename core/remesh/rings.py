"""The rings of a model-ready mesh's domain resampled at the local element size, each segment
one element edge, with a vertex at the tip of every cape or spike of land and at any corner of
land that a chord between two ring vertices would cut off."""

from __future__ import annotations

import bisect
import math
from typing import List, Optional, Tuple

import numpy as np
import shapely

from ..progress import Progress, as_progress
from ..shoreline import polygon_parts
from .domain import SAMPLES_PER_ELEMENT
from .sizing import SizeField

MIN_RING_VERTICES = 4
MAX_REPAIRS = 30  # rounds of splitting chords that cross, before a ring keeps its own vertices
LAND_SPIKE = 120.0  # degrees: a cape or spike of land into the water sharper than this gets a ring vertex at its tip
LAND_CORNER = 0.2  # of a chord: where the ring behind it reaches further than this past it (land meshed), a vertex goes there
LAND_CORNER_APART = 0.25  # of a chord along the ring: ... unless that point is this close to one of its ends,
LAND_CORNER_SHORTEST = 0.35  # of the element size: or an edge to it would be shorter (a thin element on it),
LAND_CORNER_CENTROID = 0.25  # or the centroid of an element on the chord (this far off its middle) would be on water,
LAND_CORNER_WATER_ANGLE = 60.0  # degrees: or it would leave the water a corner sharper than this at the chord's ends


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


def resample_domain(domain, size: SizeField, progress: Optional[Progress] = None) -> Tuple[object, List[str]]:
    """``(polygon, notes)``: every part of ``domain`` resampled (:func:`resample_polygon`)."""
    progress = as_progress(progress)
    parts, notes = [], []
    pieces = polygon_parts(domain)
    for number, part in enumerate(pieces):
        progress.report(number / len(pieces))
        polygon, resampled = resample_polygon(part, size)
        if not resampled:
            c = part.representative_point()
            notes.append(f"the rings round ({c.x:.0f}, {c.y:.0f}) would cross when resampled at the element size; "
                         "they keep their own vertices")
        parts.append(polygon)
    return (parts[0] if len(parts) == 1 else shapely.MultiPolygon(parts)), notes


