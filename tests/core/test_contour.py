"""The raster's shoreline where the bed crosses the level (core.contour, raster_mesh's default
SHORE=contour): against a known smooth shoreline, against GDAL's own contour of real meshes
rasterised, and the thresholds of islands and water bodies."""

import charts
import numpy as np
import pytest
import realdata
import shapely

from automesh.core.contour import NOT_LARGEST, OFF_THE_EDGE, SMALL_WATER, contour_water, level_water
from automesh.core.mesh import DEPTH_SOURCE_NAMES
from automesh.core.raster import Grid, mask_polygon, raster_land, raster_mesh
from automesh.core.remesh import QualityOptions

from ..conftest import needs_gmsh

NARROW = 1000.0  # m: the channel's width


def elevation_grid(water, cell: float) -> Grid:
    values, x0, y0 = charts.elevation_raster(water, cell)
    return Grid(values=values, x0=x0, y0=y0, dx=cell, dy=cell, crs="EPSG:32618")


def meshed(mesh):
    return shapely.union_all(shapely.polygons(mesh.nodes[mesh.triangles][:, :, :2]))


def iou(a, b) -> float:
    return shapely.area(shapely.intersection(a, b)) / shapely.area(shapely.union(a, b))


@pytest.mark.parametrize("across", [5, 15])
def test_the_contour_finds_a_known_shoreline_that_the_cells_staircase_misses(across):
    water = charts.estuary(NARROW)
    grid = elevation_grid(water, NARROW / across)
    contour = raster_mesh(grid, z_is_depth=False)
    cells = raster_mesh(grid, z_is_depth=False, shore="cells")
    assert iou(meshed(contour), water) >= 0.99
    assert iou(meshed(cells), water) < iou(meshed(contour), water) - 0.005
    assert len(contour.rings) == 2  # the island open
    assert shapely.get_num_interior_rings(contour.boundary) == 1


def test_the_contour_nodes_lie_at_the_level_and_the_raster_edge_keeps_its_depths():
    rows, cols = 40, 60
    r, c = np.mgrid[0:rows, 0:cols]
    elevation = 0.1 * (c - 20.3) + 0.02 * r  # a shore running north-south near column 20, water to the west
    grid = Grid(values=elevation, x0=0.0, y0=0.0, dx=10.0, dy=10.0, crs="EPSG:32618")
    for level in (0.0, 1.5):
        mesh = raster_mesh(grid, z_is_depth=False, shoreline_level=level)
        ring = mesh.nodes[np.unique(np.concatenate(mesh.rings))]
        inland = (ring[:, 0] > 1e-6) & (ring[:, 1] < -1e-6) & (ring[:, 1] > -rows * 10.0 + 1e-6)
        assert inland.sum() > 20 and np.all(ring[inland, 2] == level)
        # On the raster's edge: the bilinear surface of the cells (the edge cells' own half-cell beyond).
        column = np.clip(ring[~inland, 0] / 10.0 - 0.5, 0, cols - 1)
        row = np.clip(-ring[~inland, 1] / 10.0 - 0.5, 0, rows - 1)
        assert np.allclose(ring[~inland, 2], 0.1 * (column - 20.3) + 0.02 * row, atol=1e-9)
        row = np.clip(-ring[inland, 1] / 10.0 - 0.5, 0, rows - 1)  # beyond the edge rows: their copy
        shore_x = 10.0 * (20.3 + 0.5 - 0.2 * row + 10.0 * level)
        assert np.allclose(ring[inland, 0], shore_x, atol=0.1 * 10.0)  # on the plane's contour, simplified
    depths = raster_mesh(Grid(values=-elevation, x0=0.0, y0=0.0, dx=10.0, dy=10.0, crs="EPSG:32618"),
                         shoreline_level=1.5)
    assert depths.z_is_depth and np.isclose(depths.nodes[:, 2], -1.5).sum() > 20  # the level as a depth


def test_islands_and_water_bodies_have_their_own_thresholds_and_the_log_counts_them():
    elevation = np.full((50, 70), -5.0)  # open water reaching the raster's edge everywhere...
    elevation[:, 40:] = 5.0  # ...but the east, land
    elevation[10:12, 10] = 3.0  # an island of 2 cells
    elevation[20:25, 20:24] = 3.0  # an island of 20 cells
    elevation[5:7, 50:52] = -2.0  # a pond of 4 cells
    elevation[30:36, 50:56] = -2.0  # a pond of 36 cells
    grid = Grid(values=elevation, x0=0.0, y0=0.0, dx=10.0, dy=10.0, crs="EPSG:32618")
    messages = []
    from automesh.core.progress import Progress

    mesh = raster_mesh(grid, z_is_depth=False, min_area_cells=10, min_island_cells=5,
                       progress=Progress(lambda fraction, message: messages.append(message or "")))
    area = meshed(mesh)
    assert shapely.get_num_geometries(area) == 2
    assert sum(len(part.interiors) for part in mesh.boundary.geoms) == 1
    assert area.covers(shapely.Point(105, -115))  # the small island meshed over
    assert not area.intersects(shapely.Point(215, -225))  # the larger one open
    assert not area.intersects(shapely.Point(505, -55)) and area.covers(shapely.Point(525, -325))
    assert set(mesh.dropped_reasons) == {SMALL_WATER} and sorted(mesh.dropped_rows) == [400, 401, 470, 471]
    text = "\n".join(messages)
    assert "2 water bodies meshed, 1 island open in them" in text
    assert "1 water body smaller than 10 cells left out (MIN_AREA)" in text
    assert "1 island smaller than 5 cells meshed over (MIN_ISLAND)" in text
    largest = raster_mesh(grid, z_is_depth=False, keep="largest")
    assert shapely.get_num_geometries(meshed(largest)) == 1 and set(largest.dropped_reasons) == {NOT_LARGEST}
    assert len(largest.dropped_rows) == 40  # both ponds, every wet cell of them
    open_sea = raster_mesh(grid, z_is_depth=False, keep="edge", shore="cells")
    assert set(open_sea.dropped_reasons) == {OFF_THE_EDGE} and len(open_sea.dropped_rows) == 40


def test_nodata_and_cells_at_the_level_give_valid_rings_half_way():
    rng = np.random.default_rng(7)
    elevation = np.round(rng.normal(0.0, 2.0, (80, 90)))  # a whole-metre DEM: many cells exactly at 0
    elevation[30:40, 30:45] = np.nan
    water = level_water(elevation, 0.0, 0.0, 0.0, 1.0, 1.0)
    assert water.is_valid and water.area > 0
    r, c = np.mgrid[0:80, 0:90]
    x, y = c.ravel() + 0.5, -(r.ravel() + 0.5)
    inside = shapely.contains_xy(water, x, y).reshape(80, 90)
    wet = np.isfinite(elevation) & (elevation < 0)
    assert np.array_equal(inside, wet)  # every wet centre in, every other out (at the level: dry)
    lake = np.full((20, 20), 3.0)
    lake[5:15, 5:15] = -1.0
    lake[9:11, 9:11] = np.nan  # no data in the lake: dry, its edge half-way to the water
    found = contour_water(lake, lake, 0.0, 0.0, 0.0, 1.0, 1.0, min_island_cells=1)
    hole = shapely.Polygon(found.polygon.interiors[0])
    assert hole.area == pytest.approx(2.0 * 2.0 - 4 * 0.125)  # half-way, its corners cut by the squares
    filled = contour_water(lake, lake, 0.0, 0.0, 0.0, 1.0, 1.0, min_island_cells=5)
    assert shapely.get_num_interior_rings(filled.polygon) == 0 and np.isfinite(filled.values[9:11, 9:11]).all()


@needs_gmsh
def test_the_quality_mesh_follows_the_contour_smoothly_at_the_element_size():
    cell, element = 30.0, 100.0
    r, c = np.mgrid[0:120, 0:160]
    x, y = (c + 0.5) * cell, -(r + 0.5) * cell
    angle = np.radians(20.0)
    across = (x - 2400) * np.sin(angle) - (y + 1800) * np.cos(angle)  # a straight shore at 20 degrees
    grid = Grid(values=-0.05 * across, x0=0.0, y0=0.0, dx=cell, dy=cell, crs="EPSG:32618")
    for shore, tolerance in (("contour", 1e-6), ("cells", 0.75 * cell)):
        mesh = raster_mesh(grid, z_is_depth=False, shore=shore, quality=QualityOptions(element_size=element))
        ring = max(mesh.rings, key=len)
        xy = mesh.nodes[ring, :2]
        offset = (xy[:, 0] - 2400) * np.sin(angle) - (xy[:, 1] + 1800) * np.cos(angle)
        on = np.abs(offset) < tolerance
        gaps = np.hypot(*np.diff(np.vstack([xy, xy[:1]]), axis=0).T)[on & np.roll(on, -1)]
        assert (mesh.quality["min_angle"] >= 25).mean() >= 0.99
        if shore == "contour":  # on the shore line itself, a vertex per element, at the level
            assert on.sum() > 40 and gaps.min() >= element / 3 and 0.8 * element < np.median(gaps) < 1.2 * element
            assert np.all(mesh.nodes[ring[on], 2] == 0.0)
            assert set(np.asarray(DEPTH_SOURCE_NAMES)[mesh.depth_source[ring[on]]]) == {"shore"}
        else:  # the staircase's corners
            assert np.median(gaps) < 0.6 * element


@pytest.mark.parametrize("name", ["shinnecock", "mississippi"])
def test_a_real_mesh_at_coarse_cells_matches_gdals_contour(name):
    case = realdata.projected_case(name)
    if case is None:
        pytest.skip(realdata.missing_reason(*realdata.CASES[name]))
    values, (x0, y0, cell) = realdata.rasterised(*case, 100)  # the river a few cells wide
    pytest.importorskip("osgeo.gdal", reason="GDAL's Python bindings (python3-gdal, with QGIS) give the reference")
    theirs = realdata.gdal_level_water(-values, x0, y0, cell)
    ours = level_water(-values, 0.0, x0, y0, cell, cell)
    staircase = mask_polygon(Grid(values=values, x0=x0, y0=y0, dx=cell, dy=cell), values > 0)
    assert iou(ours, theirs) >= 0.99
    assert iou(staircase, theirs) < iou(ours, theirs) - 0.01


def test_a_depth_rasters_land_is_bounded_by_its_contour_and_no_data_is_not_land():
    elevation = np.full((40, 60), -4.0)
    elevation[:, :20] = 4.0  # land on the west: the contour half-way between columns 19 and 20
    elevation[10:12, 40:42] = 3.0  # a rock of 4 cells, the contour round it inside the cells
    elevation[30:, 30:] = np.nan  # no data offshore
    grid = Grid(values=elevation, x0=0.0, y0=0.0, dx=10.0, dy=10.0, crs="EPSG:32618")
    land = raster_land(grid, z_is_depth=False)
    assert land.is_valid and shapely.get_num_geometries(land) == 1  # the rock's contour is under 4 cells
    assert land.area == pytest.approx(200.0 * 400.0)
    assert not land.intersects(shapely.Point(450, -350))  # no data: unknown, not land
    with_rock = raster_land(grid, z_is_depth=False, min_island_cells=1)
    assert shapely.get_num_geometries(with_rock) == 2
    assert raster_land(Grid(values=np.full((5, 5), 3.0), x0=0.0, y0=0.0, dx=1.0, dy=1.0), z_is_depth=True) is None
    utm = raster_land(Grid(values=elevation, x0=-75.0, y0=37.0, dx=1e-4, dy=1e-4, crs="EPSG:4326"), False,
                      target_crs="EPSG:32618")
    assert utm.is_valid and 300000 < utm.bounds[0] < 700000


def test_a_pond_on_an_island_meshed_over_is_water_of_the_water_round_it():
    elevation = np.full((30, 30), -5.0)
    elevation[10:18, 10:18] = 3.0  # an island of 64 cells
    elevation[13:15, 13:15] = -2.0  # its pond
    found = contour_water(elevation, elevation, 0.0, 0.0, 0.0, 1.0, 1.0, min_water_cells=1, min_island_cells=100)
    assert found.polygon.is_valid and found.polygon.geom_type == "Polygon" and not found.polygon.interiors
    assert found.notes[0] == "1 water body meshed, 0 islands open in it"
    assert found.wet.all() and found.dropped.size == 0
    kept = contour_water(elevation, elevation, 0.0, 0.0, 0.0, 1.0, 1.0, min_water_cells=1, min_island_cells=4)
    assert shapely.get_num_geometries(kept.polygon) == 2 and kept.notes[0] == "2 water bodies meshed, 1 island open in them"
