"""Write the demo scatter set: soundings of a made-up harbour, in WGS 84 longitude/latitude.

    python tools/make_sample.py [OUT.csv]      (default: samples/harbour.csv, and its open boundaries)
    python tools/make_sample.py --check        (exit 1 if a shipped file differs)

The water body, in local metres round (75.8 W, 36.9 N): open sea to the south of a wavy coast,
a 100 m wide inlet through a 300 m barrier, an elliptical harbour basin with an island, a dredged
channel from the inlet to a quay, and a narrow winding river leaving the basin to the north.
Soundings lie on jittered grids whose spacing follows the usual survey practice (coarse offshore,
fine in the inlet and river). Depths are in metres, positive down. Everything is computed from a
fixed seed with plain numpy, so the file is the same on every machine.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ORIGIN_LON, ORIGIN_LAT = -75.8, 36.9
SHIPPED = Path(__file__).resolve().parent.parent / "samples" / "harbour.csv"
SHIPPED_BOUNDARIES = SHIPPED.with_name("harbour_open_boundaries.geojson")
SEA_SPACING, RIVER_SPACING = 85.0, 18.0


def coast_y(x):
    return 60.0 * np.sin(x / 400.0)


def basin_r2(x, y):
    return (x / 1800.0) ** 2 + ((y - 1300.0) / 1000.0) ** 2


def island_r2(x, y):
    return ((x - 500.0) / 350.0) ** 2 + ((y - 1400.0) / 180.0) ** 2


def river_offset(x, y):
    return x - (-900.0 + 150.0 * np.sin((y - 2000.0) / 200.0))


def in_sea(x, y):
    return (np.abs(x) <= 2500) & (y >= -1800) & (y < coast_y(x))


def in_inlet(x, y):
    return (np.abs(x) < 50.0) & (y >= coast_y(x)) & (y <= 330.0)


def in_basin(x, y):
    return (basin_r2(x, y) < 1.0) & (island_r2(x, y) > 1.0)


def in_river(x, y):
    return (np.abs(river_offset(x, y)) < 40.0) & (y >= 2000.0) & (y <= 3000.0) & (basin_r2(x, y) >= 0.9)


def in_water(x, y):
    return in_sea(x, y) | in_inlet(x, y) | in_basin(x, y) | in_river(x, y)


def depth(x, y):
    """Depth in metres, positive down."""
    d = np.where(in_sea(x, y), 3.0 + 12.0 * np.clip(-y / 1800.0, 0, 1), 0.0)
    d = np.where(in_inlet(x, y), 8.0 - 0.002 * np.abs(x) ** 1.5, d)
    d = np.where(in_basin(x, y), 0.5 + 4.5 * (1.0 - basin_r2(x, y)) * np.clip((island_r2(x, y) - 1.0) / 1.5, 0.2, 1), d)
    # Dredged channel from the inlet to a quay at (-1000, 1000), 60 m wide, 7 m deep.
    ax, ay, bx, by = 0.0, 330.0, -1000.0, 1000.0
    t = np.clip(((x - ax) * (bx - ax) + (y - ay) * (by - ay)) / ((bx - ax) ** 2 + (by - ay) ** 2), 0, 1)
    off = np.hypot(x - (ax + t * (bx - ax)), y - (ay + t * (by - ay)))
    d = np.where(in_basin(x, y) & (off < 30.0), np.maximum(d, 7.0), d)
    d = np.where(in_river(x, y), 2.5 - 0.5 * (np.abs(river_offset(x, y)) / 40.0) ** 2, d)
    return d


def jittered_grid(rng, x0, x1, y0, y1, spacing, keep):
    xs = np.arange(x0, x1 + spacing / 2, spacing)
    ys = np.arange(y0, y1 + spacing / 2, spacing)
    gx, gy = np.meshgrid(xs, ys)
    gx = gx.ravel() + rng.uniform(-0.3, 0.3, gx.size) * spacing
    gy = gy.ravel() + rng.uniform(-0.3, 0.3, gy.size) * spacing
    inside = keep(gx, gy)
    return gx[inside], gy[inside]


def soundings():
    """``(n, 3)``: x, y in local metres and depth, positive down."""
    rng = np.random.default_rng(20181491)
    parts = [
        jittered_grid(rng, -2500, 2500, -1800, 60, SEA_SPACING, in_sea),
        jittered_grid(rng, -1800, 1800, 300, 2300, 50.0, lambda x, y: in_basin(x, y) & ~in_river(x, y)),
        jittered_grid(rng, -60, 60, -60, 340, 15.0, lambda x, y: in_inlet(x, y) & ~in_sea(x, y)),
        jittered_grid(rng, -1100, -700, 2000, 3000, RIVER_SPACING, lambda x, y: in_river(x, y) & ~in_basin(x, y)),
    ]
    x = np.concatenate([p[0] for p in parts])
    y = np.concatenate([p[1] for p in parts])
    return np.column_stack([x, y, depth(x, y)])


def to_lonlat(x, y):
    """Local metres to WGS 84 degrees (series for the length of a degree at the origin)."""
    phi = np.radians(ORIGIN_LAT)
    per_lat = 111132.92 - 559.82 * np.cos(2 * phi) + 1.175 * np.cos(4 * phi)
    per_lon = 111412.84 * np.cos(phi) - 93.5 * np.cos(3 * phi)
    return ORIGIN_LON + x / per_lon, ORIGIN_LAT + y / per_lat


def csv_text() -> str:
    xyz = soundings()
    lon, lat = to_lonlat(xyz[:, 0], xyz[:, 1])
    lines = ["id,lon,lat,depth"]
    lines += [f"{i + 1},{lo:.7f},{la:.7f},{d:.2f}" for i, (lo, la, d) in enumerate(zip(lon, lat, xyz[:, 2]))]
    return "\n".join(lines) + "\n"


def open_boundary_lines():
    """``[(kind, properties, (k, 2) local metres)]``: the demo's open boundaries, drawn as a user
    would, roughly along the outermost soundings: an M2 tide of 0.5 m on the three open sides
    of the sea, and a river of 20 m3/s coming in at the river's upper end."""
    top = 2000.0 + RIVER_SPACING * np.floor(1000.0 / RIVER_SPACING)  # the last row of river soundings
    west, east = -2500.0, -2500.0 + SEA_SPACING * np.floor(5000.0 / SEA_SPACING)  # the sea grid's columns
    sea = np.array([[west, coast_y(west)], [west, -1800.0], [east, -1800.0], [east, coast_y(east)]])
    centre = -900.0 + 150.0 * np.sin((top - 2000.0) / 200.0)
    river = np.array([[centre - 50.0, top], [centre + 50.0, top]])
    return [("tide", {"name": "sea", "amplitude": 0.5, "period": 12.42, "phase": 0.0}, sea),
            ("inflow", {"name": "river", "discharge": 20.0}, river)]


def boundaries_text() -> str:
    """The open boundaries as GeoJSON in WGS 84 longitude/latitude."""
    import json

    features = []
    for kind, properties, xy in open_boundary_lines():
        lon, lat = to_lonlat(xy[:, 0], xy[:, 1])
        features.append({"type": "Feature", "properties": {"kind": kind, **properties},
                         "geometry": {"type": "LineString",
                                      "coordinates": [[round(float(a), 7), round(float(b), 7)] for a, b in zip(lon, lat)]}})
    return json.dumps({"type": "FeatureCollection", "name": "harbour_open_boundaries", "features": features}, indent=1) + "\n"


def main(argv) -> int:
    files = ((SHIPPED, csv_text()), (SHIPPED_BOUNDARIES, boundaries_text()))
    if argv[1:] == ["--check"]:
        stale = [path.name for path, text in files if not path.exists() or path.read_text() != text]
        print(f"{', '.join(stale)} differ: run tools/make_sample.py" if stale else "the samples are up to date")
        return 1 if stale else 0
    out = Path(argv[1]) if len(argv) > 1 else SHIPPED
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(files[0][1])
    out.with_name(SHIPPED_BOUNDARIES.name).write_text(files[1][1])
    print(f"wrote {out} ({files[0][1].count(chr(10)) - 1} soundings) and {out.with_name(SHIPPED_BOUNDARIES.name)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
