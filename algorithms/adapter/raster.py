"""A raster layer read through GDAL into the arrays of a core Grid, and the CRS to mesh it in."""

from __future__ import annotations

import numpy as np
from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsProcessingException,
)

from .crs import choose_target_crs

MAX_RASTER_CELLS = 250_000_000  # about 2 GB as float64, 10 GB by the end of a cell mesh: read by windows beyond


def raster_cells(layer) -> int:
    return int(layer.width()) * int(layer.height()) if layer is not None and layer.isValid() else 0


def raster_file(layer, band: int, name: str = "INPUT"):
    """The core's :class:`RasterFile` of ``band`` of a raster layer GDAL reads (for rasters read
    by windows), or a clear error."""
    from ...core.windows import RasterFile
    from .crs import crs_for_core

    if layer is None or not layer.isValid():
        raise QgsProcessingException(f"the {name} raster could not be opened; choose a raster layer")
    if layer.providerType() != "gdal":
        raise QgsProcessingException(f"the {name} raster {layer.name()!r} is not a file GDAL can read (provider "
                                     f"{layer.providerType()}); save it as a GeoTIFF first (Export > Save As)")
    try:
        return RasterFile.open(layer.source().split("|")[0], band, crs=crs_for_core(layer.crs()))
    except ValueError as error:
        raise QgsProcessingException(f"{name}: {error}") from None


def read_raster(layer, band: int, feedback, name: str = "INPUT", window=None):
    """``(values (rows, cols) float64 with NaN for nodata, (x0, y0, dx, dy))`` of ``band`` of a
    raster layer read through GDAL (whole, or the cells over ``window``: (xmin, ymin, xmax, ymax)
    in the raster's CRS); a clear error, naming the parameter ``name``, for what cannot be read."""
    raster = raster_file(layer, band, name)
    column, row, columns, rows = 0, 0, raster.cols, raster.rows
    if window is not None:
        first = np.clip(np.floor([(window[0] - raster.x0) / raster.dx, (raster.y0 - window[3]) / raster.dy])
                        .astype(int) - 1, 0, None)
        last = np.minimum(np.ceil([(window[2] - raster.x0) / raster.dx, (raster.y0 - window[1]) / raster.dy])
                          .astype(int) + 1, [raster.cols, raster.rows])
        column, row = int(first[0]), int(first[1])
        columns, rows = max(int(last[0]) - column, 0), max(int(last[1]) - row, 0)
        if columns == 0 or rows == 0:
            raise QgsProcessingException(f"the {name} raster does not cover the points; check that it is the right "
                                         "raster and that its CRS is right")
    cells = columns * rows
    if cells > MAX_RASTER_CELLS:
        raise QgsProcessingException(
            f"the {name} raster has {cells / 1e6:.0f} million cells (more than {MAX_RASTER_CELLS / 1e6:.0f} million, "
            f"{8 * cells / 2 ** 30:.0f} GB as numbers) over the area to mesh; clip it to the water you want "
            "('Clip raster by extent') or resample it to larger cells ('Warp (reproject)' with a target resolution)")
    feedback.pushInfo(f"reading {columns} x {rows} cells of band {band}" +
                      (f" (of {raster.cols} x {raster.rows})" if cells < raster.cells else ""))
    values = raster.read(row, column, rows, columns)
    return values, (raster.x0 + column * raster.dx, raster.y0 - row * raster.dy, raster.dx, raster.dy)


def raster_target_crs(layer, requested: QgsCoordinateReferenceSystem, feedback) -> QgsCoordinateReferenceSystem:
    """The CRS to mesh a raster in (:func:`.crs.choose_target_crs`, on its extent's corners)."""
    extent = layer.extent()
    corners = np.array([[extent.xMinimum(), extent.yMinimum()], [extent.xMaximum(), extent.yMinimum()],
                        [extent.xMaximum(), extent.yMaximum()], [extent.xMinimum(), extent.yMaximum()]])
    return choose_target_crs(layer.crs(), corners, requested, feedback, what="the raster")


DEPTH_RASTER_MARGIN = 0.25  # of the span of the points (or EXTENT): the DEM read round them, for the model area


def read_depth_raster(alg, parameters, context, target: QgsCoordinateReferenceSystem, areas, shoreline, feedback):
    """``(sample, shoreline)``: the ``sample(points) -> depth`` of ``alg``'s optional DEPTH_RASTER
    (points in ``target``, depth positive down, NaN where the raster has no data), or None; and
    the ``shoreline`` given, or where it has no WATER or LAND (and DEPTH_RASTER_LAND is on) the
    raster's land as its LAND. Only its cells round the ``areas`` are read: ``(k, 2+)`` arrays of
    points in ``target`` (the soundings) or shapely geometries (the EXTENT, a boundary polygon),
    None where absent."""
    from qgis.core import QgsCoordinateTransform, QgsRectangle

    from ...core.raster import Grid, raster_land
    from ...core.shoreline import Shoreline
    from ...core.units import area_text
    from .crs import crs_for_core

    if not parameters.get(alg.DEPTH_RASTER):
        return None, shoreline
    layer = alg.parameterAsRasterLayer(parameters, alg.DEPTH_RASTER, context)
    if layer is not None and not layer.crs().isValid():
        raise QgsProcessingException("the DEPTH_RASTER has no CRS; set the CRS its cells are in, in the layer's "
                                     "properties")
    corners = [np.reshape(a.bounds, (2, 2)) if hasattr(a, "bounds") else np.asarray(a)[:, :2]
               for a in areas if a is not None]
    area = np.vstack(corners)
    low, high = area.min(axis=0), area.max(axis=0)
    margin = DEPTH_RASTER_MARGIN * float((high - low).max()) + 1.0
    box = QgsRectangle(*(low - margin), *(high + margin))
    if layer is not None and layer.crs() != target:
        box = QgsCoordinateTransform(target, layer.crs(), context.transformContext()).transformBoundingBox(box)
    window = (box.xMinimum(), box.yMinimum(), box.xMaximum(), box.yMaximum())
    values, (x0, y0, dx, dy) = read_raster(layer, 1, feedback, "DEPTH_RASTER", window)
    is_depth = alg.parameterAsEnum(parameters, alg.DEPTH_RASTER_CONVENTION, context) == 0
    try:
        grid = Grid(values=values, x0=x0, y0=y0, dx=dx, dy=dy, crs=crs_for_core(layer.crs()))
    except ValueError as error:
        raise QgsProcessingException(f"DEPTH_RASTER: {error}") from None
    feedback.pushInfo(f"DEPTH_RASTER: {int(np.isfinite(values).sum()):,} cells with data, as "
                      f"{'depths' if is_depth else 'elevations'}")
    sample = grid.depth_sampler(crs_for_core(target), is_depth)
    if (shoreline is not None and shoreline.has_shore) or not alg.parameterAsBool(parameters, alg.DEPTH_RASTER_LAND,
                                                                                   context):
        return sample, shoreline
    land = raster_land(grid, is_depth, crs_for_core(target))
    if land is None:
        feedback.pushInfo("DEPTH_RASTER: no land (no cell at or above 0 m): it gives the depths only")
        return sample, shoreline
    parts = list(getattr(land, "geoms", [land]))
    feedback.pushInfo(f"DEPTH_RASTER: its land, bounded by its 0 m contour ({len(parts):,} parts, "
                      f"{area_text(float(land.area))}), is the LAND, as no WATER or LAND is given "
                      "(DEPTH_RASTER_LAND=false: the depths only)")
    try:
        return sample, Shoreline(land=land, extent=shoreline.extent if shoreline is not None else None)
    except ValueError as error:
        raise QgsProcessingException(f"DEPTH_RASTER: {error}") from None
