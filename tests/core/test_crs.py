"""The projected CRS a mesh is made in: UTM zones from lon/lat extents."""

import numpy as np
import pytest

from automesh.core import crs


@pytest.mark.parametrize("extent, expected", [
    ((-75.9, 36.8, -75.7, 37.0), "EPSG:32618"),      # the demo harbour
    ((-72.92, 40.38, -72.03, 40.99), "EPSG:32618"),  # Shinnecock Inlet
    ((-90.84, 29.92, -90.30, 30.09), "EPSG:32615"),  # Mississippi at New Orleans
    ((-77.2, -12.1, -77.0, -11.9), "EPSG:32718"),    # Callao, Peru: south
    ((151.1, -34.0, 151.3, -33.8), "EPSG:32756"),    # Sydney
    ((-73.0, 40.0, -71.5, 41.0), "EPSG:32618"),      # across the 18/19 border, centre in 18
    ((-71.9, 40.0, -70.0, 41.0), "EPSG:32619"),      # across the border, centre in 19
])
def test_zone_holds_the_centre(extent, expected):
    assert crs.utm_crs_for_extent(*extent) == expected


def test_extent_across_the_antimeridian_is_the_narrow_one():
    lon = np.array([179.2, 179.9, -179.8, -179.1])
    lat = np.array([-17.0, -16.5, -16.8, -16.2])
    west, south, east, north = crs.lonlat_extent(lon, lat)
    assert west == pytest.approx(179.2) and east == pytest.approx(-179.1)
    assert crs.utm_crs_for_lonlat(lon, lat) in ("EPSG:32760", "EPSG:32701")


def test_fiji_centre_west_of_the_antimeridian_is_zone_60():
    lon = np.array([178.0, 179.0, 179.5, -179.9])
    lat = np.array([-18.0, -17.0, -17.5, -17.2])
    assert crs.utm_crs_for_lonlat(lon, lat) == "EPSG:32760"


@pytest.mark.parametrize("south, north", [(84.5, 85.0), (-81.0, -79.0)])
def test_polar_data_ask_for_a_polar_crs(south, north):
    with pytest.raises(ValueError, match="polar stereographic"):
        crs.utm_crs_for_extent(10.0, south, 11.0, north)


def test_geographic_and_projected():
    assert crs.is_geographic("EPSG:4326")
    assert not crs.is_geographic("EPSG:32618")
    assert "UTM" in crs.crs_wkt("EPSG:32618")
