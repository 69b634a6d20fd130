"""The CRS policy at the edge: QGIS CRS objects to the core's CRS strings, and the one choice of
the CRS a mesh is made in."""

from __future__ import annotations

from typing import Optional

import numpy as np
from qgis.core import QgsCoordinateReferenceSystem, QgsProcessingException

from ...core import crs as core_crs
from .. import compat

WGS84 = "EPSG:4326"


def crs_for_core(crs: QgsCoordinateReferenceSystem) -> str:
    """An authority id, or WKT2 where there is none, for the core (never ``authid().split``)."""
    return crs.authid() if crs.authid() else crs.toWkt(compat.WKT2)


def qgis_crs(text: Optional[str]) -> QgsCoordinateReferenceSystem:
    """The QGIS CRS of a core CRS string (authority id or WKT); an invalid CRS for None."""
    if not text:
        return QgsCoordinateReferenceSystem()
    crs = QgsCoordinateReferenceSystem(text)
    return crs if crs.isValid() else QgsCoordinateReferenceSystem.fromWkt(text)


def is_metres(crs: QgsCoordinateReferenceSystem) -> bool:
    return not crs.isGeographic() and crs.mapUnits() == compat.METRES


def describe(crs: QgsCoordinateReferenceSystem) -> str:
    return crs.authid() or crs.description()


DEGREE_LIKE_SPAN = 5.0  # projected data all within +-180/+-90 that span less than this are degrees (a harbour: 0.05)


def choose_target_crs(source: QgsCoordinateReferenceSystem, xy: np.ndarray,
                      requested: Optional[QgsCoordinateReferenceSystem], feedback,
                      what: str = "the input layer") -> QgsCoordinateReferenceSystem:
    """The CRS to mesh in, for data in ``source`` whose coordinates ``xy (n, 2)`` (the points,
    or a raster's corners) are given: ``requested`` when valid (and not in degrees); else
    ``source`` when it is projected in metres; else the WGS 84 UTM zone that pyproj picks for
    the data. The data's own CRS must be there and fit its coordinates, whatever is
    requested: TARGET_CRS is the CRS to mesh in, not the data's. ``what`` names the data in the
    messages."""
    if not source.isValid():
        raise QgsProcessingException(
            f"{what} has no CRS; set the CRS its coordinates are in, in the layer's properties (Source > Assigned "
            "Coordinate Reference System; EPSG:4326 for longitudes and latitudes). TARGET_CRS is the CRS to mesh "
            "in, not the data's")
    if xy.shape[0] == 0:
        raise QgsProcessingException("the input layer has no points; give a layer with at least three depth points")
    check_coordinates_fit(source, xy, what)
    if requested is not None and requested.isValid():
        if requested.isGeographic():
            raise QgsProcessingException(
                f"TARGET_CRS {describe(requested)} is in degrees; a mesh is made in a projected CRS in "
                "metres: choose one (e.g. the local UTM zone) or leave TARGET_CRS empty to let AutoMesh "
                "pick the UTM zone"
            )
        return requested
    if is_metres(source):
        return source
    lonlat = core_crs.transform_xy(xy, crs_for_core(source), WGS84)
    lonlat = lonlat[np.isfinite(lonlat).all(axis=1)]
    if lonlat.shape[0] == 0 or (np.abs(lonlat[:, 1]) > 90).any():
        raise QgsProcessingException(
            f"{what}'s coordinates are not positions in its CRS {describe(source)}; "
            "set the layer's real CRS in its properties")
    try:
        authid = core_crs.utm_crs_for_lonlat(lonlat[:, 0], lonlat[:, 1])
    except ValueError as error:
        raise QgsProcessingException(str(error)) from None
    target = QgsCoordinateReferenceSystem(authid)
    feedback.pushInfo(
        f"{what}'s CRS {describe(source)} is not projected in metres; meshing in {authid} ({target.description()})"
    )
    return target


def check_coordinates_fit(source: QgsCoordinateReferenceSystem, xy: np.ndarray, what: str) -> None:
    """A clear error where the coordinates ``xy (n, 2)`` cannot be in ``source``: beyond +-360 /
    +-90 in a CRS in degrees, or all within +-180 / +-90 and spanning under DEGREE_LIKE_SPAN
    units in a projected one (longitudes and latitudes labelled as metres)."""
    xy = xy[np.isfinite(xy).all(axis=1)]
    if xy.shape[0] == 0:
        return
    if source.isGeographic():
        if (np.abs(xy[:, 0]) > 360).any() or (np.abs(xy[:, 1]) > 90).any():
            raise QgsProcessingException(
                f"{what}'s CRS is {describe(source)}, but its coordinates are not longitudes "
                f"and latitudes (they reach {float(np.abs(xy).max()):.6g}); set the layer's real CRS in its properties")
        return
    span = float(np.ptp(xy, axis=0).max())
    if (np.abs(xy[:, 0]) <= 180).all() and (np.abs(xy[:, 1]) <= 90).all() and 0 < span < DEGREE_LIKE_SPAN:
        units = "metres" if is_metres(source) else "map units"
        raise QgsProcessingException(
            f"{what}'s coordinates all lie within +-180 and +-90 and span {span:.3g} {units} of its CRS "
            f"{describe(source)}: they look like longitudes and latitudes, not {units}; set the layer's CRS to "
            "the one they are in (EPSG:4326 for longitudes and latitudes) in its properties")
