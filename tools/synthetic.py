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
