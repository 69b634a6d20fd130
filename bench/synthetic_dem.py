"""A synthetic coastal DEM as a VRT mosaic of GeoTIFF tiles, of any size (10^9 cells and more).

    .venv/bin/python bench/synthetic_dem.py FOLDER [--rows 25000] [--cols 40000] [--tile 5000] [--cell 2]

The bed (elevations, positive up, EPSG:32618) is a closed-form function of x and y, so every
tile is computed on its own and a tile's cells never depend on the tiling: a sloping shelf under a
coast that winds at three scales, an estuary with a meandering channel cut into the land, a few
dozen islands and shoals offshore, and a ripple of a few decimetres that gives the contour detail
at every scale. The tests build small ones; the Dask benchmark builds 10^9 cells (4 GB of
float32 tiles, about a minute).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

ORIGIN = (400000.0, 4500000.0)  # north-west corner, EPSG:32618
NODATA = -9999.0


def elevation(x: np.ndarray, y: np.ndarray, width: float, height: float) -> np.ndarray:
    """``(rows, cols)`` bed elevation (m, positive up) at ``x (cols,)``, ``y (rows,)``: metres from
    the north-west corner, y down; the land in the west, the sea in the east."""
    yy, xx = y[:, None], x[None, :]
    coast = (0.42 * width + 0.05 * width * np.sin(2 * np.pi * yy / (0.35 * height))
             + 0.012 * width * np.sin(2 * np.pi * yy / (0.08 * height) + 1.0)
             + 0.003 * width * np.sin(2 * np.pi * yy / (0.017 * height) + 2.0))
    z = 0.004 * (coast - xx) + 1.5  # a shelf that deepens offshore
    channel_y = 0.55 * height + 0.04 * height * np.sin(2 * np.pi * xx / (0.2 * width))
    estuary = np.exp(-((yy - channel_y) / (0.01 * height + 0.02 * np.clip(xx / width, 0, 1) * height)) ** 2)
    inland = (xx > 0.12 * width) & (xx < coast + 0.02 * width)
    z = np.where(inland, np.minimum(z, z * (1.0 - estuary) - 8.0 * estuary), z)  # the estuary's channel
    rng = np.random.default_rng(7)
    for _ in range(40):  # islands and shoals offshore
        cx, cy = rng.uniform(0.45, 0.95) * width, rng.uniform(0.05, 0.95) * height
        radius, rise = rng.uniform(0.004, 0.02) * width, rng.uniform(0.6, 1.4)
        local = 0.004 * (0.42 * width - cx)  # the shelf's depth there, so the peak breaks the surface by `rise`
        columns = np.flatnonzero(np.abs(x - cx) < 4 * radius)  # exp(-16) beyond: nothing to add
        lines = np.flatnonzero(np.abs(y - cy) < 4 * radius)
        if columns.size and lines.size:
            patch = np.ix_(lines, columns)
            z[patch] += (rise - local + 1.5) * np.exp(-((x[columns][None, :] - cx) ** 2
                                                        + (y[lines][:, None] - cy) ** 2) / radius ** 2)
    return z + 0.4 * np.sin(xx / 37.0) * np.cos(yy / 53.0)


def build(folder: Path, rows: int, cols: int, tile: int, cell: float, hole: bool = False) -> Path:
    """The VRT of ``rows x cols`` cells of ``cell`` metres in ``tile``-cell square GeoTIFF tiles
    (float32, internally tiled 512 x 512, uncompressed for fast windowed reads) under ``folder``;
    ``hole``: one patch of nodata cells offshore. Returns the VRT's path."""
    from osgeo import gdal, osr

    folder.mkdir(parents=True, exist_ok=True)
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(32618)
    width, height = cols * cell, rows * cell
    paths = []
    for r0 in range(0, rows, tile):
        for c0 in range(0, cols, tile):
            nr, nc = min(tile, rows - r0), min(tile, cols - c0)
            path = folder / f"tile_{r0:06d}_{c0:06d}.tif"
            paths.append(str(path))
            if path.exists():
                continue
            x = (c0 + np.arange(nc) + 0.5) * cell
            y = (r0 + np.arange(nr) + 0.5) * cell
            z = elevation(x, y, width, height).astype(np.float32)
            if hole:
                yy, xx = np.meshgrid(y, x, indexing="ij")
                z[np.hypot(xx - 0.8 * width, yy - 0.3 * height) < 0.03 * width] = NODATA
            options = ["TILED=YES", "BLOCKXSIZE=512", "BLOCKYSIZE=512"] if min(nr, nc) >= 512 else []
            dataset = gdal.GetDriverByName("GTiff").Create(str(path) + ".part", nc, nr, 1, gdal.GDT_Float32, options)
            dataset.SetGeoTransform((ORIGIN[0] + c0 * cell, cell, 0.0, ORIGIN[1] - r0 * cell, 0.0, -cell))
            dataset.SetProjection(srs.ExportToWkt())
            band = dataset.GetRasterBand(1)
            band.SetNoDataValue(NODATA)
            band.WriteArray(z)
            dataset = None
            Path(str(path) + ".part").rename(path)
    vrt = folder / "dem.vrt"
    gdal.BuildVRT(str(vrt), paths).FlushCache()
    return vrt


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folder", type=Path)
    parser.add_argument("--rows", type=int, default=25000)
    parser.add_argument("--cols", type=int, default=40000)
    parser.add_argument("--tile", type=int, default=5000)
    parser.add_argument("--cell", type=float, default=2.0)
    arguments = parser.parse_args()
    vrt = build(arguments.folder, arguments.rows, arguments.cols, arguments.tile, arguments.cell)
    tiles = math.ceil(arguments.rows / arguments.tile) * math.ceil(arguments.cols / arguments.tile)
    print(f"{vrt}: {arguments.rows} x {arguments.cols} = {arguments.rows * arguments.cols / 1e9:.2f} billion cells "
          f"of {arguments.cell:g} m, {tiles} tiles")


if __name__ == "__main__":
    main()
