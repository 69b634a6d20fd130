"""Synthetic scatter sets whose water polygon is known, for the fidelity benchmark.

Each case gives ``(xyz (n, 3), truth polygon)`` in metres. Like a human-made mesh or a survey
with a digitised shoreline, every case has nodes along the shore (so a perfect boundary is
reachable) and soundings inside, at the local spacing the case sets.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import shapely

sys.path.insert(0, str(Path(__file__).resolve().parent))
import make_sample  # noqa: E402


def shore_nodes(polygon, spacing) -> np.ndarray:
    """Nodes along every ring of ``polygon`` at ``spacing(x, y)`` metres apart."""
    rings = []
    for part in getattr(polygon, "geoms", [polygon]):
        rings += [part.exterior, *part.interiors]
    out = []
    for ring in rings:
        dense = np.asarray(shapely.segmentize(ring, 2.0).coords)[:-1]
        step = np.hypot(*np.diff(np.vstack([dense, dense[:1]]), axis=0).T)
        travelled = 0.0
        chosen = [dense[0]]
        for point, length in zip(dense[1:], step[:-1]):
            travelled += length
            if travelled >= spacing(point[0], point[1]):
                chosen.append(point)
                travelled = 0.0
        out.append(np.asarray(chosen))
    return np.vstack(out)


def interior_nodes(rng, polygon, spacing_value, keep_off) -> np.ndarray:
    x0, y0, x1, y1 = polygon.bounds
    xs = np.arange(x0, x1, spacing_value)
    ys = np.arange(y0, y1, spacing_value)
    gx, gy = np.meshgrid(xs, ys)
    gx = gx.ravel() + rng.uniform(-0.3, 0.3, gx.size) * spacing_value
    gy = gy.ravel() + rng.uniform(-0.3, 0.3, gy.size) * spacing_value
    shapely.prepare(polygon)
    inside = shapely.contains_xy(polygon, gx, gy)
    pts = np.column_stack([gx[inside], gy[inside]])
    far = shapely.distance(polygon.boundary, shapely.points(pts)) >= keep_off * spacing_value
    return pts[far]


def harbour():
    """The demo harbour with its shore digitised: sea 85 m, basin 50 m, river 18 m, inlet 15 m."""
    rng = np.random.default_rng(7)
    x = np.linspace(-2500, 2500, 1001)
    sea = shapely.Polygon(np.vstack([[[-2500, -1800]], np.column_stack([x, make_sample.coast_y(x)]), [[2500, -1800]]]))
    inlet = shapely.box(-50, -100, 50, 330)
    t = np.linspace(0, 2 * np.pi, 721)
    basin = shapely.Polygon(np.column_stack([1800 * np.cos(t), 1300 + 1000 * np.sin(t)]))
    island = shapely.Polygon(np.column_stack([500 + 350 * np.cos(t), 1400 + 180 * np.sin(t)]))
    y = np.linspace(2000, 3000, 201)
    centre = shapely.LineString(np.column_stack([-900 + 150 * np.sin((y - 2000) / 200), y]))
    river = shapely.intersection(shapely.buffer(centre, 40, cap_style="flat"), shapely.box(-1500, 2000, 0, 3000))
    water = shapely.difference(shapely.union_all([sea, inlet, basin, river]), island)
    water = shapely.normalize(shapely.simplify(water, 0.5))

    def spacing(px, py):
        if abs(px) < 60 and -20 < py < 340:
            return 15.0
        if py > 2050 and shapely.intersects_xy(river, px, py):
            return 18.0
        return 85.0 if py < 100 else 50.0

    parts = [shore_nodes(water, spacing)]
    for region, s in ((shapely.intersection(water, shapely.box(-2600, -1900, 2600, 80)), 85.0),
                      (shapely.intersection(water, shapely.box(-2000, 340, 2000, 2400)), 50.0),
                      (shapely.intersection(water, shapely.box(-60, -20, 60, 340)), 15.0),
                      (shapely.intersection(water, shapely.box(-1500, 2350, 0, 3000)), 18.0)):
        parts.append(interior_nodes(rng, region, s, keep_off=0.45))
    xy = np.unique(np.vstack(parts).round(3), axis=0)
    return np.column_stack([xy, make_sample.depth(xy[:, 0], xy[:, 1])]), water


def survey_lines():
    """A lagoon with an island surveyed along east-west lines 60 m apart that run from shore to
    shore, a sounding every 3 m (0.3 m track noise), each line ending on the shore: 20:1
    anisotropy, and nothing else along the shore (as in a survey without a digitised shoreline).
    """
    rng = np.random.default_rng(11)
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    r = 1500 + 250 * np.sin(3 * t) + 120 * np.cos(5 * t)
    lagoon = shapely.Polygon(np.column_stack([r * np.cos(t), 0.6 * r * np.sin(t)]))
    island = shapely.Polygon(np.column_stack([300 + 220 * np.cos(t), -100 + 140 * np.sin(t)]))
    water = shapely.difference(lagoon, island)
    shapely.prepare(water)
    points = []
    for y in np.arange(-1110, 1110, 60.0):
        x = np.arange(-2000, 2000, 3.0)
        line = shapely.LineString(np.column_stack([x, y + 8 * np.sin(x / 300)]))
        for piece in getattr(shapely.intersection(line, water), "geoms", [shapely.intersection(line, water)]):
            if piece.is_empty or piece.length < 6:
                continue
            coords = np.asarray(piece.coords)
            inner = np.asarray(shapely.segmentize(piece, 3.0).coords)[1:-1]
            inner = inner + rng.normal(0, 0.3, inner.shape)
            inner = inner[shapely.contains_xy(water, inner[:, 0], inner[:, 1])]
            points += [coords[:1], inner, coords[-1:]]
    xy = np.unique(np.vstack(points).round(3), axis=0)
    depth = 2 + 6 * (1 - (xy[:, 0] / 1800) ** 2).clip(0)
    # The truth is the water the lines cover: between the first and last line of each stretch
    # of shore there is nothing to mesh, so the polygon is the lagoon cut to the lines' span.
    covered = shapely.intersection(water, shapely.box(-2000, xy[:, 1].min(), 2000, xy[:, 1].max()))
    return np.column_stack([xy, depth]), covered


def pinched():
    """Two basins joined by a 40 m channel (two spacings, one row of soundings down it), and a
    third water body beyond a 50 m strip of land (2.5 spacings): 20 m spacing everywhere. The
    channel must stay open, the strip unwebbed."""
    rng = np.random.default_rng(5)
    west = shapely.box(0, 0, 600, 600)
    east = shapely.box(1000, 0, 1600, 600)
    channel = shapely.box(600, 280, 1000, 320)
    north = shapely.box(0, 650, 1600, 1000)  # 50 m of land between it and the basins
    water = shapely.union_all([west, east, channel, north])
    parts = [shore_nodes(water, lambda px, py: 20.0), interior_nodes(rng, water, 20.0, keep_off=0.45)]
    xy = np.unique(np.vstack(parts).round(3), axis=0)
    return np.column_stack([xy, np.full(xy.shape[0], 3.0)]), water


def uniform_random():
    """The paper's random scatter: 20,000 uniform random soundings in a 10 km square. Nothing is
    land, so the truth is their convex hull: a method must open no hole."""
    rng = np.random.default_rng(3)
    xy = rng.random((20000, 2)) * 10000.0
    return np.column_stack([xy, rng.random(xy.shape[0]) * 10]), shapely.convex_hull(shapely.multipoints(xy))


CASES = {"synthetic harbour": harbour, "synthetic survey lines": survey_lines, "synthetic pinched": pinched,
         "synthetic uniform random": uniform_random}


def oblique_survey(angle_deg: float = 30.0, track: float = 40.0, along: float = 5.0, seed: int = 13):
    """Survey lines ``track`` m apart, a sounding every ``along`` m, across a bay whose east shore
    meets them at ``angle_deg`` on the whole (90 = square on) and wanders in capes and coves, each
    line ending on the shore and no node along the shore between the line ends (a survey without
    a digitised shoreline)."""
    rng = np.random.default_rng(seed)
    theta = np.radians(angle_deg)
    # The shore: a line through (1500, 0) at angle theta to the east-west survey lines.
    far = 10000.0
    direction = np.array([np.cos(theta), np.sin(theta)])
    left = np.array([-direction[1], direction[0]])  # the west side of a shore running north-east
    origin = np.array([1500.0, 0.0])
    t = np.linspace(-far, far, 20001)
    # The shore wanders: capes and coves of 3 tracks' depth every 25 tracks, so land lies between
    # neighbouring line ends.
    shore = origin + t[:, None] * direction + (3.0 * track * np.sin(2 * np.pi * t / (25.0 * track)))[:, None] * left
    land_free = shapely.Polygon(np.vstack([shore, shore[-1] + far * left, shore[0] + far * left]))
    water = shapely.intersection(shapely.box(-1500, -1000, 3000, 1000), land_free)
    shapely.prepare(water)
    points = []
    for y in np.arange(-980.0, 980.0, track):
        x = np.arange(-1500.0, 3000.0, along)
        line = shapely.LineString(np.column_stack([x, y + 2.0 * np.sin(x / 200.0)]))
        piece = shapely.intersection(line, water)
        for part in getattr(piece, "geoms", [piece]):
            if part.is_empty or part.length < 2 * along:
                continue
            dense = np.asarray(shapely.segmentize(part, along).coords)
            inner = dense[1:-1] + rng.normal(0, 0.2, dense[1:-1].shape)
            inner = inner[shapely.contains_xy(water, inner[:, 0], inner[:, 1])]
            points += [dense[:1], inner, dense[-1:]]
    xy = np.unique(np.vstack(points).round(3), axis=0)
    covered = shapely.intersection(water, shapely.box(-1500, xy[:, 1].min(), 3000, xy[:, 1].max()))
    return np.column_stack([xy, np.full(xy.shape[0], 4.0)]), covered


def _winding(length: float, amplitude: float, wavelength: float, step: float = 5.0):
    x = np.arange(0.0, length + step, step)
    return shapely.LineString(np.column_stack([x, amplitude * np.sin(2 * np.pi * x / wavelength)]))


def narrow_river(elements: float = 1.0, spacing: float = 20.0):
    """A river ``elements`` node spacings wide winding 3 km through land into a bay, nodes on both
    banks (and down the middle when two or more wide): the channel must stay, its banks unwebbed."""
    rng = np.random.default_rng(17)
    width = elements * spacing
    river = shapely.buffer(_winding(3000.0, 300.0, 1500.0), 0.5 * width, cap_style="flat")
    bay = shapely.box(2950, -1200, 4200, 1200)
    water = shapely.union(river, bay)
    parts = [shore_nodes(water, lambda px, py: spacing)]
    if elements >= 2:
        centre = _winding(3000.0, 300.0, 1500.0)
        middle = np.asarray(shapely.segmentize(centre, spacing).coords)[1:-1]
        parts.append(middle)
    parts.append(interior_nodes(rng, bay, spacing, keep_off=0.45))
    xy = np.unique(np.vstack(parts).round(3), axis=0)
    return np.column_stack([xy, np.full(xy.shape[0], 3.0)]), water


def fjords(spacing: float = 50.0):
    """A coast with five long narrow inlets (2 to 4 spacings wide, 15 to 30 long) and a cove,
    open sea beyond: the inlet heads must not web the land between them."""
    rng = np.random.default_rng(19)
    sea = shapely.box(0, -3000, 6000, 0)
    inlets = []
    for k, (width, length) in enumerate([(2, 30), (3, 20), (4, 25), (2.5, 15), (3, 28)]):
        x = 600 + k * 1100
        path = shapely.LineString([(x, -10), (x + 150, length * spacing * 0.5), (x - 100, length * spacing)])
        inlets.append(shapely.buffer(path, 0.5 * width * spacing, cap_style="flat", join_style="mitre"))
    cove = shapely.buffer(shapely.Point(3000, 0), 400).intersection(shapely.box(2600, -10, 3400, 400))
    water = shapely.union_all([sea, cove, *inlets])
    parts = [shore_nodes(water, lambda px, py: spacing), interior_nodes(rng, water, spacing, keep_off=0.45)]
    xy = np.unique(np.vstack(parts).round(3), axis=0)
    return np.column_stack([xy, np.full(xy.shape[0], 10.0)]), water


def archipelago(spacing: float = 40.0):
    """Open water with islands from half an element to five elements wide (circles, shore nodes
    at the spacing round each): those wider than two elements must open."""
    rng = np.random.default_rng(23)
    sea = shapely.box(0, 0, 4000, 3000)
    islands = []
    for row, width in enumerate([0.5, 1.0, 2.0, 3.0, 5.0]):
        for col in range(4):
            centre = (500 + col * 1000 + 150 * (row % 2), 300 + row * 580)
            islands.append(shapely.buffer(shapely.Point(centre), 0.5 * width * spacing, quad_segs=16))
    water = shapely.difference(sea, shapely.union_all(islands))
    parts = [shore_nodes(water, lambda px, py: spacing), interior_nodes(rng, water, spacing, keep_off=0.45)]
    xy = np.unique(np.vstack(parts).round(3), axis=0)
    return np.column_stack([xy, np.full(xy.shape[0], 8.0)]), water


def barrier_island(spacing: float = 60.0):
    """A barrier island one spacing wide between the sea and a lagoon, shore nodes on both its
    sides, an inlet through it at one end: the island must stay land (no bridge)."""
    rng = np.random.default_rng(29)
    sea = shapely.box(0, 0, 5000, 1500)
    lagoon = shapely.box(0, 1500 + spacing, 5000, 2500)
    inlet = shapely.box(4200, 1400, 4400, 1700)
    water = shapely.union_all([sea, lagoon, inlet])
    parts = [shore_nodes(water, lambda px, py: spacing), interior_nodes(rng, water, spacing, keep_off=0.45)]
    xy = np.unique(np.vstack(parts).round(3), axis=0)
    return np.column_stack([xy, np.full(xy.shape[0], 5.0)]), water


def levee(spacing: float = 60.0, width: float = 0.4):
    """A river and its floodplain, both water, parted by a levee ``width`` node spacings wide
    for most of their length, shore nodes on both its banks (staggered, as digitised): the
    levee must stay land (no bridge), the water beside it water."""
    rng = np.random.default_rng(31)
    centre = _winding(4000.0, 150.0, 4000.0)
    valley = shapely.buffer(centre, 600.0, cap_style="flat")
    crest = shapely.offset_curve(centre, 200.0)
    wall = shapely.intersection(shapely.buffer(crest, 0.5 * width * spacing, cap_style="flat"),
                                shapely.box(-100, -1000, 3300, 1000))
    water = shapely.difference(valley, wall)
    parts = [shore_nodes(water, lambda px, py: spacing), interior_nodes(rng, water, spacing, keep_off=0.45)]
    xy = np.unique(np.vstack(parts).round(3), axis=0)
    return np.column_stack([xy, np.full(xy.shape[0], 4.0)]), water


def river_sections(section: float = 50.0, along: float = 2.0, width: float = 150.0, seed: int = 5):
    """A river ``width`` m wide meandering 4 km (bends of 250 m radius on the centre line),
    surveyed by cross-sections ``section`` m apart along it, bank to bank, a sounding every
    ``along`` m (0.2 m position noise): a channel survey, with nothing along the banks between
    the sections. The truth is the water the sections span: the polygon through their ends."""
    rng = np.random.default_rng(seed)
    s = np.arange(0.0, 4000.0, 5.0)
    centre = shapely.LineString(np.column_stack([s, 400.0 * np.sin(2 * np.pi * s / 2000.0)]))
    across = np.arange(-width / 2, width / 2 + 1e-9, along)
    sections = []
    for distance in np.arange(section / 2, centre.length - section / 2, section):
        here = np.asarray(centre.interpolate(distance).coords[0])
        ahead = np.asarray(centre.interpolate(distance + 1.0).coords[0])
        tangent = (ahead - here) / np.hypot(*(ahead - here))
        normal = np.array([-tangent[1], tangent[0]])
        sections.append(here + across[:, None] * normal + rng.normal(0.0, 0.2, (across.size, 2)))
    xy = np.vstack(sections)
    banks = np.vstack([[line[0] for line in sections], [line[-1] for line in sections][::-1]])
    return np.column_stack([xy, np.full(xy.shape[0], 3.0)]), shapely.Polygon(banks)


ROBUSTNESS_CASES = {
    **{f"survey {angle} deg, tracks {track} m": (lambda angle=angle, track=track: oblique_survey(angle, track))
       for angle in (15, 30, 60) for track in (20, 40, 60)},
    **{f"survey {angle} deg, tracks {track} m, soundings 2 m":
       (lambda angle=angle, track=track: oblique_survey(angle, track, 2.0))
       for angle in (15, 30, 60) for track in (20, 40, 60)},
    "river 1 element wide": lambda: narrow_river(1.0),
    "river 2 elements wide": lambda: narrow_river(2.0),
    "fjord coast": fjords,
    "archipelago": archipelago,
    "barrier island": barrier_island,
    "levee 0.4 spacings wide": levee,
    **{f"river sections {section} m apart, soundings {along} m":
       (lambda section=section, along=along: river_sections(section, along))
       for section, along in ((50, 2), (25, 10), (100, 1))},
}
