"""Synthetic cases of the water a modeller has: a shoreline given as LAND, soundings that stop
short of it and leave gaps, as real surveys do (the shoreline-domain benchmark and its tests).

Each case gives a :class:`Case`: the soundings ``xyz (n, 3)`` (depth positive down, 0 at the
shore), the ``land`` polygon (the shoreline), the ``water`` of the model area (the truth: what a
mesh should fill), the ``open_sea`` lines (the model area's edges that are not shore) and the
``element_size`` the case is meshed at. Made from fixed seeds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import shapely


@dataclass(frozen=True)
class Case:
    xyz: np.ndarray
    land: Optional[object]
    water: object
    open_sea: object
    element_size: float


def _wiggly(x: np.ndarray, rng, base: float, amplitude: float) -> np.ndarray:
    """A coastline's y at ``x``: ``base`` plus bays, capes and a fine wiggle (a detailed chart)."""
    y = base + amplitude * (np.sin(x / 900.0) + 0.5 * np.sin(x / 310.0 + 1.0) + 0.25 * np.sin(x / 97.0 + 2.0))
    return y + rng.normal(0.0, 2.0, x.size)


def _depth(xy: np.ndarray, shore) -> np.ndarray:
    """Depth growing from 0 at the shore to 25 m two kilometres out."""
    distance = shapely.distance(shore, shapely.points(xy))
    return 25.0 * np.tanh(distance / 2000.0)


def chart(seed: int = 3) -> Case:
    """A chart's bay, 10 by 8 km: a detailed coast to the north with two creeks, three islands;
    soundings on a jittered 150 m grid that stop 300-800 m short of the shore, two patches of
    1.2 km without soundings out in the bay, and a line of soundings up each creek. The chart's
    sheet edges in the water are the open sea."""
    rng = np.random.default_rng(seed)
    box = shapely.box(0.0, 0.0, 10000.0, 8000.0)
    x = np.linspace(-100.0, 10100.0, 5101)
    coast = np.column_stack([x, _wiggly(x, rng, 6000.0, 500.0)])
    mainland = shapely.Polygon(np.vstack([coast, [[10100.0, 8100.0], [-100.0, 8100.0]]]))
    creeks = [shapely.LineString([(2500.0, 7000.0), (2700.0, 6200.0), (2600.0, 5000.0)]).buffer(60.0),
              shapely.LineString([(7300.0, 7200.0), (7100.0, 6400.0), (7250.0, 5300.0)]).buffer(45.0)]
    islands = [shapely.Point(3000.0, 2500.0).buffer(350.0), shapely.Point(6500.0, 3500.0).buffer(250.0),
               shapely.Point(8200.0, 1600.0).buffer(180.0)]
    land = shapely.union_all([shapely.difference(mainland, shapely.union_all(creeks)), *islands])
    land = shapely.intersection(land, box.buffer(100.0))
    water = shapely.difference(box, land)
    gx, gy = np.meshgrid(np.arange(75.0, 10000.0, 150.0), np.arange(75.0, 8000.0, 150.0))
    xy = np.column_stack([gx.ravel(), gy.ravel()]) + rng.uniform(-40.0, 40.0, (gx.size, 2))
    shore = shapely.boundary(land)
    stop_short = 300.0 + 500.0 * rng.random(xy.shape[0])
    keep = shapely.contains_xy(water, xy[:, 0], xy[:, 1]) & (shapely.distance(shore, shapely.points(xy)) > stop_short)
    for centre in ((4800.0, 3000.0), (1500.0, 1300.0)):
        keep &= np.hypot(*(xy - centre).T) > 600.0
    xy = xy[keep]
    # The chart's creek soundings, one every 60 m up each creek: a soundings mesh joins them to
    # the bay's across the creek banks.
    creek_lines = [shapely.LineString([(2500.0, 7000.0), (2700.0, 6200.0), (2600.0, 5000.0)]),
                   shapely.LineString([(7300.0, 7200.0), (7100.0, 6400.0), (7250.0, 5300.0)])]
    along = [line.interpolate(np.arange(30.0, line.length, 60.0)) for line in creek_lines]
    creek = shapely.get_coordinates(np.concatenate(along)) + rng.uniform(-5.0, 5.0, (sum(map(len, along)), 2))
    creek = creek[shapely.contains_xy(water, creek[:, 0], creek[:, 1])]
    xy = np.vstack([xy, creek])
    open_sea = shapely.difference(shapely.boundary(box), land.buffer(1.0))
    return Case(xyz=np.column_stack([xy, _depth(xy, shore)]), land=land, water=water, open_sea=open_sea,
                element_size=150.0)


def ship_tracks(seed: int = 5) -> Case:
    """Single-beam ship tracks running towards a coast: six tracks 3 km apart with a sounding every
    50 m, wandering, each ending 4-6 km from the shore (no survey reaches it). The model area is
    the sea between the outer tracks, up to the coast."""
    rng = np.random.default_rng(seed)
    x = np.linspace(-500.0, 20500.0, 4201)
    coast = np.column_stack([x, _wiggly(x, rng, 30000.0, 1500.0)])
    land = shapely.Polygon(np.vstack([coast, [[20500.0, 36000.0], [-500.0, 36000.0]]]))
    shore = shapely.boundary(land)
    tracks = []
    for k in range(6):
        along = np.arange(0.0, 36000.0, 50.0)
        track = np.column_stack([2500.0 + 3000.0 * k + 400.0 * np.sin(along / 5000.0 + k) + rng.normal(0.0, 3.0, along.size),
                                 along])
        end = 4000.0 + 2000.0 * rng.random()
        tracks.append(track[shapely.distance(shore, shapely.points(track)) > end])
    xy = np.vstack(tracks)
    water = shapely.difference(shapely.box(2500.0, 0.0, 17500.0, 36000.0), land)
    open_sea = shapely.difference(shapely.boundary(water), land.buffer(1.0))
    return Case(xyz=np.column_stack([xy, _depth(xy, shore)]), land=land, water=water, open_sea=open_sea,
                element_size=1000.0)


def survey_with_gaps(seed: int = 11) -> Case:
    """A survey of a 3 by 2 km harbour on a jittered 20 m grid with forty gaps of 60-200 m where
    the boat did not go (no shoreline: the gaps are water)."""
    rng = np.random.default_rng(seed)
    box = shapely.box(0.0, 0.0, 3000.0, 2000.0)
    gx, gy = np.meshgrid(np.arange(10.0, 3000.0, 20.0), np.arange(10.0, 2000.0, 20.0))
    xy = np.column_stack([gx.ravel(), gy.ravel()]) + rng.uniform(-4.0, 4.0, (gx.size, 2))
    keep = np.ones(xy.shape[0], dtype=bool)
    for centre, radius in zip(rng.uniform([200.0, 200.0], [2800.0, 1800.0], (40, 2)), rng.uniform(30.0, 100.0, 40)):
        keep &= np.hypot(*(xy - centre).T) > radius
    xy = xy[keep]
    depth = 5.0 + 3.0 * np.sin(xy[:, 0] / 700.0) + 2.0 * np.cos(xy[:, 1] / 500.0)
    return Case(xyz=np.column_stack([xy, depth]), land=None, water=box, open_sea=shapely.boundary(box),
                element_size=60.0)


CASES = {"chart with soundings short of the shore": chart, "ship tracks off a coast": ship_tracks,
         "survey with gaps": survey_with_gaps}


def estuary(narrow: float = 1000.0):
    """A known smooth shoreline (the raster-contour benchmark and its tests): a sinuous channel
    ``narrow`` wide into a round bay 8 ``narrow`` across, with a round island 2.4 ``narrow``
    across; the water as a shapely Polygon."""
    t = np.linspace(0.0, 1.0, 400)
    channel = shapely.LineString(np.column_stack([t * 10 * narrow, 2 * narrow * np.sin(3 * np.pi * t)]))
    bay = shapely.Point(12 * narrow, 0.0).buffer(4 * narrow, quad_segs=64)
    island = shapely.Point(13 * narrow, narrow).buffer(1.2 * narrow, quad_segs=64)
    return shapely.difference(shapely.union(channel.buffer(narrow / 2, quad_segs=32), bay), island)


def elevation_raster(water, cell: float, pad: int = 3):
    """``(elevation (rows, cols), x0, y0)``: a bed rising a metre per metre from the shore of
    ``water`` (below 0 in it), sampled at the centres of ``cell`` square cells covering it and
    ``pad`` cells round it (north-up, ``x0``, ``y0`` the top-left corner)."""
    west, south, east, north = water.bounds
    x0, y0 = west - pad * cell, north + pad * cell
    cols, rows = int(np.ceil((east - x0) / cell)) + pad, int(np.ceil((y0 - south) / cell)) + pad
    r, c = np.mgrid[0:rows, 0:cols]
    x, y = (x0 + (c + 0.5) * cell).ravel(), (y0 - (r + 0.5) * cell).ravel()
    distance = shapely.distance(water.boundary, shapely.points(x, y))
    return np.where(shapely.contains_xy(water, x, y), -distance, distance).reshape(rows, cols), x0, y0
