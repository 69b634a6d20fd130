"""Coordinate reference systems: the projected CRS a mesh is made in.

A mesh is never made in degrees: angles and areas in degrees are distorted, and AdH rejects
elements under 1e-6 square units. When the data come in degrees (or a projected CRS that is not
in metres) the mesh is made in the WGS 84 UTM zone that pyproj chooses for the data's extent.
"""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np
from pyproj import CRS
from pyproj.aoi import AreaOfInterest
from pyproj.database import query_utm_crs_info

UTM_SOUTH_LIMIT = -80.0
UTM_NORTH_LIMIT = 84.0


def lonlat_extent(lon: np.ndarray, lat: np.ndarray) -> Tuple[float, float, float, float]:
    """``(west, south, east, north)`` in degrees of points ``lon (n,)``, ``lat (n,)``.

    Data across the antimeridian get ``west > east`` (the convention pyproj's AreaOfInterest
    uses), whichever is the narrower reading.
    """
    lon = np.asarray(lon, dtype=np.float64)
    lat = np.asarray(lat, dtype=np.float64)
    if lon.size == 0:
        raise ValueError("no points to take an extent from")
    lon = (lon + 180.0) % 360.0 - 180.0
    west, east = float(lon.min()), float(lon.max())
    shifted = lon % 360.0  # 0..360: contiguous across the antimeridian
    if float(np.ptp(shifted)) < east - west:
        west = (float(shifted.min()) + 180.0) % 360.0 - 180.0
        east = (float(shifted.max()) + 180.0) % 360.0 - 180.0
    return west, float(lat.min()), east, float(lat.max())


def utm_crs_for_extent(west: float, south: float, east: float, north: float) -> str:
    """The authority id (``EPSG:326zz`` north, ``EPSG:327zz`` south) of the WGS 84 UTM zone for
    an extent in degrees: among the zones pyproj lists for it, the one holding its centre."""
    if south < UTM_SOUTH_LIMIT or north > UTM_NORTH_LIMIT:
        raise ValueError(
            f"the data reach latitude {south if south < UTM_SOUTH_LIMIT else north:.2f}, beyond "
            "UTM's range (80 S to 84 N); set the target CRS to a polar stereographic projection "
            "such as EPSG:3413 (Arctic) or EPSG:3031 (Antarctic)"
        )
    centre_lat = 0.5 * (south + north)
    width = (east - west) % 360.0
    centre_lon = (west + 0.5 * width + 180.0) % 360.0 - 180.0
    infos = query_utm_crs_info(
        datum_name="WGS 84",
        area_of_interest=AreaOfInterest(west, south, east, north),
    )
    north_zone = centre_lat >= 0
    best = None
    for info in infos:
        code = int(info.code)
        if (32601 <= code <= 32660) != north_zone or not (32601 <= code <= 32760):
            continue
        area = info.area_of_use
        if area is None or not (area.west <= centre_lon <= area.east):
            continue
        if best is None or code < best:
            best = code
    if best is None:
        zone = int((centre_lon + 180.0) // 6.0) % 60 + 1
        best = (32600 if north_zone else 32700) + zone
    return f"EPSG:{best}"


def utm_crs_for_lonlat(lon: np.ndarray, lat: np.ndarray) -> str:
    """The UTM zone (see :func:`utm_crs_for_extent`) for points in WGS 84 degrees."""
    return utm_crs_for_extent(*lonlat_extent(lon, lat))


def parse_crs(crs: str) -> CRS:
    """The pyproj CRS of ``crs`` (authority id or WKT); a ``ValueError`` that says what to do
    where PROJ cannot read it (an empty or unknown CRS, a custom one PROJ does not know)."""
    from pyproj.exceptions import CRSError

    if not crs:
        raise ValueError("a layer has no CRS; set the CRS its coordinates are in, in the layer's properties")
    try:
        return CRS.from_user_input(crs)
    except CRSError as error:
        shown = crs if len(crs) < 60 else crs[:57] + "..."
        raise ValueError(f"PROJ cannot use the CRS {shown!r} ({str(error).splitlines()[0]}); set the layer's CRS to "
                         "one with an EPSG code in its properties") from None


def is_geographic(crs: str) -> bool:
    """True if ``crs`` (authority id or WKT) has angular coordinates."""
    return parse_crs(crs).is_geographic


def crs_wkt(crs: str) -> str:
    """``crs`` (authority id or WKT) as WKT1 (ESRI flavour), the form a ``.prj`` file holds."""
    parsed = parse_crs(crs)
    return parsed.to_wkt("WKT1_ESRI") or parsed.to_wkt()


def crs_of_prj(path) -> Optional[str]:
    """The CRS of a ``.prj`` file: its authority id where pyproj recognises it, else its WKT;
    None when there is no such file."""
    from pathlib import Path

    path = Path(path)
    if not path.is_file():
        return None
    text = path.read_text(errors="replace").strip()
    if not text:
        return None
    try:
        authority = CRS.from_user_input(text).to_authority(min_confidence=90)
    except Exception:  # pyproj raises CRSError, or others for WKT dialects it half understands
        return text
    return f"{authority[0]}:{authority[1]}" if authority else text


def transform_xy(xy: np.ndarray, source: str, target: str) -> np.ndarray:
    """``(n, 2)`` coordinates from ``source`` to ``target`` (authority ids or WKT), x/y order
    (longitude first for geographic CRSs). The input array is left as it is."""
    if source == target:
        return np.array(xy, dtype=np.float64, copy=True)
    from pyproj import Transformer

    transformer = Transformer.from_crs(parse_crs(source), parse_crs(target), always_xy=True)
    x, y = transformer.transform(xy[:, 0], xy[:, 1])
    return np.column_stack([x, y])
