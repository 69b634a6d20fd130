"""A raster layer read through GDAL into the arrays of a core Grid, and the CRS to mesh it in."""

from __future__ import annotations

import numpy as np
from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsProcessingException,
)

from .crs import choose_target_crs

MAX_RASTER_CELLS = 250_000_000  # about 2 GB as float64, 10 GB by the end of a cell mesh


def read_raster(layer, band: int, feedback):
    """``(values (rows, cols) float64 with NaN for nodata, (x0, y0, dx, dy))`` of ``band`` of a
    raster layer, read whole through GDAL; a clear error for what cannot be meshed."""
    from osgeo import gdal

    if layer is None or not layer.isValid():
        raise QgsProcessingException("the INPUT raster could not be opened; choose a raster layer")
    source = layer.source()
    dataset = gdal.Open(source.split("|")[0]) if layer.providerType() == "gdal" else None
    if dataset is None:
        raise QgsProcessingException(f"the raster {layer.name()!r} is not a file GDAL can read (provider "
                                     f"{layer.providerType()}); save it as a GeoTIFF first (Export > Save As)")
    if not 1 <= band <= dataset.RasterCount:
        raise QgsProcessingException(f"BAND {band} does not exist; the raster has {dataset.RasterCount} band(s)")
    cells = dataset.RasterXSize * dataset.RasterYSize
    if cells > MAX_RASTER_CELLS:
        raise QgsProcessingException(
            f"the raster has {cells / 1e6:.0f} million cells (more than {MAX_RASTER_CELLS / 1e6:.0f} million, "
            f"{8 * cells / 2 ** 30:.0f} GB as numbers); clip it to the water you want ('Clip raster by extent') "
            "or resample it to larger cells ('Warp (reproject)' with a target resolution)")
    x0, dx, rx, y0, ry, dy = dataset.GetGeoTransform()
    if rx or ry or dy >= 0:
        raise QgsProcessingException("the raster is rotated or south-up; warp it north-up first ('Warp (reproject)')")
    raster_band = dataset.GetRasterBand(band)
    feedback.pushInfo(f"reading {dataset.RasterXSize} x {dataset.RasterYSize} cells of band {band}")
    values = raster_band.ReadAsArray().astype(np.float64)
    nodata = raster_band.GetNoDataValue()
    if nodata is not None:
        values[values == nodata] = np.nan
    mask_flags = raster_band.GetMaskFlags()
    if not mask_flags & gdal.GMF_ALL_VALID and not mask_flags & gdal.GMF_NODATA:
        values[raster_band.GetMaskBand().ReadAsArray() == 0] = np.nan
    values[~np.isfinite(values)] = np.nan
    return values, (x0, y0, dx, -dy)


def raster_target_crs(layer, requested: QgsCoordinateReferenceSystem, feedback) -> QgsCoordinateReferenceSystem:
    """The CRS to mesh a raster in (:func:`.crs.choose_target_crs`, on its extent's corners)."""
    extent = layer.extent()
    corners = np.array([[extent.xMinimum(), extent.yMinimum()], [extent.xMaximum(), extent.yMinimum()],
                        [extent.xMaximum(), extent.yMaximum()], [extent.xMinimum(), extent.yMaximum()]])
    return choose_target_crs(layer.crs(), corners, requested, feedback, what="the raster")
