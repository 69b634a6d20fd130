"""Meshes from a bathymetry raster (core.raster): with SHORE=cells the wet mask is the boundary,
exactly; the contour's shore is tested in test_contour.py."""

import numpy as np
import pytest
import realdata
import shapely

from automesh.core.contour import SMALL_WATER
from automesh.core.engine import pythoncdt_version
from automesh.core.mesh import NO_ROW
from automesh.core.raster import Grid, mask_polygon, raster_mesh, wet_mask
from automesh.core.remesh import QualityOptions
from automesh.core.topology import signed_areas

from ..conftest import needs_gmsh

X0, Y0, CELL = 400000.0, 5000000.0, 10.0


def cells_polygon(wet: np.ndarray):
    """The union of the wet cells' squares (built cell by cell, independently of the tracing)."""
    rows, cols = np.nonzero(wet)
    boxes = shapely.box(X0 + cols * CELL, Y0 - (rows + 1) * CELL, X0 + (cols + 1) * CELL, Y0 - rows * CELL)
    return shapely.coverage_union_all(boxes)


def basin(rows=60, cols=80):
    """Depths (positive down): a basin 2-12 m deep, with an island 4 x 3 cells, a one-cell rock
    (noise), a lake of 2 cells apart, a nodata cell and two water cells meeting at a corner."""
    r, c = np.mgrid[0:rows, 0:cols]
    depth = 2.0 + 0.1 * c + 0.05 * r
    depth[:, :3] = -4.0  # a land strip on the west
    depth[20:24, 30:33] = -2.0  # the island
    depth[40, 60] = -1.0  # the rock
    depth[5:7, 10] = np.nan  # no data: a hole of two cells
    depth[50:53, 0:3] = -4.0
    depth[50, 1], depth[51, 1] = 3.0, 3.0  # a lake of 2 cells inside the land strip
    depth[10, 1] = 3.0  # a lone wet cell in the land strip
    return depth


def grid_of(depth):
    return Grid(values=depth.astype(float), x0=X0, y0=Y0, dx=CELL, dy=CELL, crs="EPSG:32618")


def test_the_wet_mask_drops_noise_fills_rocks_and_joins_corner_contacts():
    depth = basin()
    mask = wet_mask(grid_of(depth), 0.0, True, 4)
    assert mask.wet[40, 60] and mask.wet[5, 10] and mask.wet[6, 10]  # the rock and the nodata hole meshed over
    assert np.isfinite(mask.values[5, 10])
    assert not mask.wet[50, 1] and not mask.wet[51, 1]  # the 2-cell lake
    assert set(mask.dropped.tolist()) >= {50 * 80 + 1, 51 * 80 + 1}
    assert not mask.wet[20:24, 30:33].any()  # the island stays
    polygon = mask_polygon(grid_of(depth), mask.wet)
    assert polygon.is_valid and polygon.geom_type == "Polygon"
    assert shapely.area(shapely.symmetric_difference(polygon, cells_polygon(mask.wet))) < 1e-6


@pytest.mark.parametrize("flip", [False, True])
def test_water_that_meets_only_at_a_corner_is_joined_into_one_simple_polygon(flip):
    depth = np.full((12, 12), -2.0)
    depth[1:6, 1:6] = 4.0
    depth[6:11, 6:11] = 4.0  # touches the first square at one corner
    depth = depth[:, ::-1] if flip else depth
    mask = wet_mask(grid_of(depth))
    w = mask.wet
    diagonal = (w[:-1, :-1] & w[1:, 1:] & ~w[:-1, 1:] & ~w[1:, :-1]) | (w[:-1, 1:] & w[1:, :-1] & ~w[:-1, :-1] & ~w[1:, 1:])
    assert not diagonal.any() and w.sum() == 51
    polygon = mask_polygon(grid_of(depth), w)
    assert polygon.geom_type == "Polygon" and polygon.is_valid
    mesh = raster_mesh(grid_of(depth), shore="cells")
    assert len(mesh.rings) == 1


@pytest.mark.parametrize("engine", ["auto", "qhull"])
def test_a_cell_mesh_fills_the_wet_cells_exactly_with_every_island_open(engine):
    depth = basin()
    mesh = raster_mesh(grid_of(depth), engine=engine, shore="cells")
    truth = cells_polygon(wet_mask(grid_of(depth), 0.0, True, 4).wet)
    meshed = shapely.union_all(shapely.polygons(mesh.nodes[mesh.triangles][:, :, :2]))
    iou = shapely.area(shapely.intersection(meshed, truth)) / shapely.area(shapely.union(meshed, truth))
    assert iou > 0.9999
    island = shapely.box(X0 + 30 * CELL, Y0 - 24 * CELL, X0 + 33 * CELL, Y0 - 20 * CELL)
    assert shapely.area(shapely.intersection(meshed, island)) < 1e-6
    assert (signed_areas(mesh.nodes[:, :2] - mesh.nodes[:, :2].mean(axis=0), mesh.triangles) > 0).all()
    assert (mesh.node_rows == NO_ROW).all()
    assert set(mesh.dropped_reasons) == {SMALL_WATER}
    assert mesh.crs == "EPSG:32618" and mesh.z_is_depth
    if engine == "auto" and pythoncdt_version():
        assert mesh.quality["min_angle"].min() >= 44.9  # half-cell right triangles
    # depths: the cell values at the centres
    centre = np.argmin(np.hypot(mesh.nodes[:, 0] - (X0 + 40.5 * CELL), mesh.nodes[:, 1] - (Y0 - 12.5 * CELL)))
    assert mesh.nodes[centre, 2] == pytest.approx(depth[12, 40])


def test_a_stride_thins_the_nodes_and_keeps_the_shape():
    depth = basin(90, 120)
    full = raster_mesh(grid_of(depth), shore="cells")
    thin = raster_mesh(grid_of(depth), stride=3, shore="cells")
    assert thin.nodes.shape[0] < 0.3 * full.nodes.shape[0]
    a = shapely.union_all(shapely.polygons(full.nodes[full.triangles][:, :, :2]))
    b = shapely.union_all(shapely.polygons(thin.nodes[thin.triangles][:, :, :2]))
    assert shapely.area(shapely.symmetric_difference(a, b)) < 1e-6 * a.area
    assert thin.quality["min_angle"].min() > 10.0


def test_bad_rasters_are_refused_with_the_fix():
    depth = basin()
    with pytest.raises(ValueError, match="no data"):
        raster_mesh(grid_of(np.full((10, 10), np.nan)))
    with pytest.raises(ValueError, match="every cell is land"):
        raster_mesh(grid_of(-np.abs(depth) - 1.0))
    with pytest.raises(ValueError, match="SHORELINE_LEVEL 50 .*no cell is land"):
        raster_mesh(grid_of(depth), shoreline_level=50.0)
    with pytest.raises(ValueError, match="STRIDE"):
        raster_mesh(grid_of(depth), stride=0)
    with pytest.raises(ValueError, match="projected CRS"):
        raster_mesh(Grid(values=depth, x0=-75.0, y0=37.0, dx=1e-4, dy=1e-4, crs="EPSG:4326"))


def test_elevations_and_a_level_above_zero():
    depth = basin()
    by_elevation = raster_mesh(grid_of(-depth), z_is_depth=False)
    by_depth = raster_mesh(grid_of(depth))
    assert by_elevation.triangles.shape == by_depth.triangles.shape
    assert not by_elevation.z_is_depth
    higher = raster_mesh(grid_of(depth), shoreline_level=3.0)  # a flood level: more water
    assert higher.triangles.shape[0] > by_depth.triangles.shape[0]


def test_a_raster_in_degrees_is_meshed_in_utm():
    depth = basin()
    grid = Grid(values=depth, x0=-75.0, y0=37.0, dx=1e-4, dy=1e-4, crs="EPSG:4326")
    mesh = raster_mesh(grid, target_crs="EPSG:32618")
    assert mesh.crs == "EPSG:32618"
    assert 300000 < mesh.nodes[:, 0].min() < 700000
    area = shapely.area(shapely.union_all(shapely.polygons(mesh.nodes[mesh.triangles][:, :, :2])))
    cell = 1e-4 * 111_000.0  # about 11 m by 8.9 m at 37 N
    assert 0.7 < area / (wet_mask(grid).wet.sum() * cell * cell * np.cos(np.radians(37.0))) < 1.3


@needs_gmsh
def test_a_quality_mesh_of_a_raster_takes_bilinear_depths():
    rows, cols = 60, 80
    r, c = np.mgrid[0:rows, 0:cols]
    depth = 2.0 + 0.1 * c + 0.05 * r  # linear: bilinear sampling is exact inside
    depth[20:30, 30:40] = -3.0
    grid = grid_of(depth)
    mesh = raster_mesh(grid, quality=QualityOptions(element_size=40.0), shore="cells")
    x, y = mesh.nodes[:, 0], mesh.nodes[:, 1]
    expected = 2.0 + 0.1 * ((x - X0) / CELL - 0.5) + 0.05 * ((Y0 - y) / CELL - 0.5)
    far = shapely.distance(shapely.boundary(mesh.boundary), shapely.points(mesh.nodes[:, :2])) > 1.5 * CELL
    assert np.allclose(mesh.nodes[far, 2], expected[far], atol=1e-9)
    assert (mesh.quality["min_angle"] >= 25).mean() > 0.99
    island = shapely.box(X0 + 30 * CELL, Y0 - 30 * CELL, X0 + 40 * CELL, Y0 - 20 * CELL)
    meshed = shapely.union_all(shapely.polygons(mesh.nodes[mesh.triangles][:, :, :2]))
    # open, its cell corners cut by the rings resampled at the element size
    assert shapely.area(shapely.intersection(meshed, island)) < 0.1 * island.area


def test_a_real_mesh_rasterised_is_recovered():
    case = realdata.projected_case("shinnecock")
    if case is None:
        pytest.skip(realdata.missing_reason(*realdata.CASES["shinnecock"]))
    values, (x0, y0, cell) = realdata.rasterised(*case, 400)
    rows, cols = np.nonzero(values > 0)
    truth = shapely.coverage_union_all(shapely.box(x0 + cols * cell, y0 - (rows + 1) * cell, x0 + (cols + 1) * cell,
                                                   y0 - rows * cell))
    mesh = raster_mesh(Grid(values=values, x0=x0, y0=y0, dx=cell, dy=cell), shore="cells")
    meshed = shapely.union_all(shapely.polygons(mesh.nodes[mesh.triangles][:, :, :2]))
    iou = shapely.area(shapely.intersection(meshed, truth)) / shapely.area(shapely.union(meshed, truth))
    web = shapely.area(shapely.difference(meshed, truth)) / truth.area
    assert iou >= 0.995 and web < 0.001, (iou, web)
    holes = [shapely.Polygon(r.coords) for p in getattr(truth, "geoms", [truth]) for r in p.interiors]
    wide = [h for h in holes if not h.buffer(-0.999 * cell).is_empty]
    assert all(shapely.area(shapely.intersection(h, meshed)) < 0.5 * h.area for h in wide)
