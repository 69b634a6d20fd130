"""The user's own data through processing.run: rastermesh, WATER and LAND, BREAKLINES."""

import numpy as np
import pytest
import shapely
import shapely.affinity
from qgis.core import (
    QgsFeature,
    QgsGeometry,
    QgsMeshLayer,
    QgsProcessingContext,
    QgsProcessingException,
    QgsProcessingFeedback,
    QgsVectorLayer,
)

from automesh.core import adh

from ..adh_rules import check_bc
from ..conftest import memory_points, needs_cdt, needs_gmsh
from .helpers import LogRecorder, layer_of, run

X0, Y0 = 583000.0, 4508000.0


def write_tiff(path, values, x0=X0, y0=Y0, cell=10.0, epsg=32618, nodata=-9999.0):
    from osgeo import gdal, osr

    rows, cols = values.shape
    dataset = gdal.GetDriverByName("GTiff").Create(str(path), cols, rows, 1, gdal.GDT_Float32)
    dataset.SetGeoTransform((x0, cell, 0.0, y0, 0.0, -cell))
    if epsg:
        srs = osr.SpatialReference()
        srs.ImportFromEPSG(epsg)
        dataset.SetProjection(srs.ExportToWkt())
    band = dataset.GetRasterBand(1)
    band.WriteArray(np.where(np.isfinite(values), values, nodata).astype(np.float32))
    band.SetNoDataValue(nodata)
    dataset = None
    return str(path)


def bay(rows=80, cols=100):
    """Depths: a bay open to the east, an island, land on the west and north."""
    r, c = np.mgrid[0:rows, 0:cols]
    depth = 1.0 + 0.1 * c
    depth[:, :10] = -3.0
    depth[:12, :] = -2.0
    depth[40:48, 40:50] = -1.5
    depth[70:, 90:] = np.nan
    return depth


def polygon_layer(wkts, crs="EPSG:32618", kind="Polygon"):
    layer = QgsVectorLayer(f"{kind}?crs={crs}", "shapes", "memory")
    features = []
    for wkt in wkts:
        feature = QgsFeature()
        feature.setGeometry(QgsGeometry.fromWkt(wkt))
        features.append(feature)
    layer.dataProvider().addFeatures(features)
    return layer


def test_rastermesh_meshes_the_wet_cells_with_valid_outputs_and_adh_files(automesh_provider, tmp_path):
    tiff = write_tiff(tmp_path / "bay.tif", bay())
    target = tmp_path / "bay.2dm"
    result, context = run("automesh:rastermesh", {
        "INPUT": tiff, "DEPTH_CONVENTION": 0, "OUTPUT_BOUNDARY": "memory:", "OUTPUT_MESH": "memory:", "OUTPUT_DROPPED": "memory:",
        "OUTPUT_NODES": "memory:", "OUTPUT_ADH": str(target)})
    written = adh.read(target)
    assert written.triangles.shape[0] == result["ELEMENT_COUNT"] and written.nodes.shape[0] == result["NODE_COUNT"]
    check_bc(target.with_suffix(".bc").read_text(), written.materials, written.triangles)
    assert result["OUTPUT_CRS"] == "EPSG:32618"
    boundary = layer_of(result, "OUTPUT_BOUNDARY", context)
    assert boundary.crs().authid() == "EPSG:32618"
    feature = next(boundary.getFeatures())
    assert feature["holes"] == 1  # the island
    wet = (bay() > 0).sum()
    # The level's contour lies between the last wet centre and the first dry one: within half a
    # cell of the staircase of the wet cells on every shore, and not on it.
    staircase = wet * 100.0
    assert 1.0 < abs(feature.geometry().area() - staircase) < 0.5 * 10.0 * feature["perimeter"]
    assert QgsMeshLayer(str(target), "bay", "mdal").isValid()
    hot = target.with_suffix(".hot").read_text().splitlines()
    assert f"ND {written.nodes.shape[0]}" in hot  # an initial depth for every node
    nodes = layer_of(result, "OUTPUT_NODES", context)
    sources = {f["depth_source"] for f in nodes.getFeatures()}
    assert sources == {"shore", "raster"}
    cells, context = run("automesh:rastermesh", {"INPUT": tiff, "DEPTH_CONVENTION": 0, "SHORE": 1,
                                                 "OUTPUT_BOUNDARY": "memory:", "OUTPUT_MESH": "memory:"})
    exact = next(layer_of(cells, "OUTPUT_BOUNDARY", context).getFeatures())
    assert abs(exact.geometry().area() - staircase) < 1e-3


def test_rastermesh_keeps_the_islands_and_water_bodies_asked_for(automesh_provider, tmp_path):
    depth = bay()
    depth[20:22, 20:22] = -1.0  # a 4-cell island
    depth[2:8, 2:8] = 2.0  # a pond of 36 cells on land
    tiff = write_tiff(tmp_path / "ponds.tif", depth)
    feedback = LogRecorder()
    result, context = run("automesh:rastermesh", {"INPUT": tiff, "DEPTH_CONVENTION": 0, "MIN_AREA": 40, "MIN_ISLAND": 5,
                                                  "OUTPUT_BOUNDARY": "memory:", "OUTPUT_DROPPED": "memory:",
                                                  "OUTPUT_MESH": "memory:"},
                          feedback=feedback)
    parts = list(layer_of(result, "OUTPUT_BOUNDARY", context).getFeatures())
    assert len(parts) == 1 and parts[0]["holes"] == 1  # the pond left out, the 4-cell island meshed over
    dropped = list(layer_of(result, "OUTPUT_DROPPED", context).getFeatures())
    assert len(dropped) == 36 and {f["reason"] for f in dropped} == {"in a water body smaller than MIN_AREA cells"}
    text = "\n".join(feedback.infos)
    assert "1 water body meshed, 1 island open in it" in text and "(MIN_ISLAND)" in text and "(MIN_AREA)" in text
    largest, context = run("automesh:rastermesh", {"INPUT": tiff, "DEPTH_CONVENTION": 0, "KEEP": 1,
                                                   "OUTPUT_BOUNDARY": "memory:", "OUTPUT_DROPPED": "memory:",
                                                   "OUTPUT_MESH": "memory:"})
    assert len(list(layer_of(largest, "OUTPUT_BOUNDARY", context).getFeatures())) == 1
    assert layer_of(largest, "OUTPUT_DROPPED", context).featureCount() == 36


@needs_cdt
def test_a_raster_too_big_to_hold_is_read_by_windows_with_the_same_mesh(automesh_provider, tmp_path, monkeypatch):
    from automesh.algorithms import rastermesh

    depth = bay()
    depth[2:8, 2:8] = 2.0  # a pond of 36 cells on land, left out
    tiff = write_tiff(tmp_path / "bay.tif", depth)
    parameters = {"INPUT": tiff, "DEPTH_CONVENTION": 0, "MIN_AREA": 40, "NODES": 1, "ELEMENT_SIZE": 40,
                  "OUTPUT_MESH": "memory:", "OUTPUT_DROPPED": "memory:", "OUTPUT_NODES": "memory:"}
    whole, _ = run("automesh:rastermesh", parameters)
    monkeypatch.setattr(rastermesh, "MAX_RASTER_CELLS", 1000)  # 8,000 cells: "too big"
    feedback = LogRecorder()
    windowed, context = run("automesh:rastermesh", parameters, feedback=feedback)
    assert "read by windows, never whole" in "\n".join(feedback.infos)
    assert windowed["ELEMENT_COUNT"] == pytest.approx(whole["ELEMENT_COUNT"], rel=0.01)
    assert layer_of(windowed, "OUTPUT_DROPPED", context).featureCount() == 36
    assert layer_of(windowed, "OUTPUT_MESH", context).crs().authid() == "EPSG:32618"
    with pytest.raises(QgsProcessingException, match="read by windows, for the quality mesh .* set NODES=1"):
        run("automesh:rastermesh", {**parameters, "NODES": 0})
    with pytest.raises(QgsProcessingException, match="SHORE=0"):
        run("automesh:rastermesh", {**parameters, "SHORE": 1})


def test_the_dask_scheduler_is_a_processing_setting(automesh_provider, monkeypatch):
    from processing.core.ProcessingConfig import ProcessingConfig

    from automesh.algorithms.adapter.cluster import SCHEDULER_SETTING, cluster_choice

    assert ProcessingConfig.getSetting(SCHEDULER_SETTING) == ""
    monkeypatch.setenv("AUTOMESH_DASK_SCHEDULER", "tcp://10.0.0.5:8786")
    assert cluster_choice().address == "tcp://10.0.0.5:8786"
    ProcessingConfig.setSettingValue(SCHEDULER_SETTING, "tcp://192.168.1.2:8786")
    try:
        assert cluster_choice().address == "tcp://192.168.1.2:8786"  # the setting before the environment
    finally:
        ProcessingConfig.setSettingValue(SCHEDULER_SETTING, "")


def test_rastermesh_in_degrees_is_meshed_in_utm(automesh_provider, tmp_path):
    tiff = write_tiff(tmp_path / "geo.tif", bay(), x0=-75.0, y0=40.7, cell=1e-4, epsg=4326)
    result, context = run("automesh:rastermesh", {"INPUT": tiff, "DEPTH_CONVENTION": 0, "OUTPUT_MESH": "memory:"})
    assert result["OUTPUT_CRS"] == "EPSG:32618"
    mesh = layer_of(result, "OUTPUT_MESH", context)
    assert mesh.crs().authid() == "EPSG:32618" and 300000 < mesh.extent().xMinimum() < 700000


@pytest.mark.parametrize("epsg, target, message", [
    (None, "EPSG:32618", "the raster has no CRS; set the CRS its coordinates are in.*TARGET_CRS is the CRS to mesh in"),
    (None, None, "the raster has no CRS"),
    (32615, None, "the raster's coordinates all lie within \\+-180 and \\+-90 .*they look like longitudes"),
    (32615, "EPSG:32615", "they look like longitudes and latitudes, not metres"),
])
def test_a_raster_without_its_crs_or_in_degrees_labelled_metres_is_refused(automesh_provider, tmp_path, epsg, target,
                                                                           message):
    # A netCDF DEM in lon/lat without a CRS, or labelled with a metre CRS: TARGET_CRS cannot mend it.
    tiff = write_tiff(tmp_path / "geo.tif", bay(), x0=-94.0, y0=29.0, cell=1e-4, epsg=epsg)
    extra = {"TARGET_CRS": target} if target else {}
    with pytest.raises(QgsProcessingException, match=message):
        run("automesh:rastermesh", {"INPUT": tiff, "DEPTH_CONVENTION": 0, "OUTPUT_MESH": str(tmp_path / "m.gpkg"),
                                    "OUTPUT_ADH": str(tmp_path / "m.2dm"), **extra})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["geo.tif"], "nothing written"


@pytest.mark.parametrize("values, level, message", [
    (np.full((20, 20), np.nan), 0.0, "no data"),
    (-np.abs(bay()) - 1.0, 0.0, "every cell is land"),
    (bay(), 500.0, "SHORELINE_LEVEL 500"),
])
def test_rastermesh_refuses_bad_rasters_with_a_message(automesh_provider, tmp_path, values, level, message):
    tiff = write_tiff(tmp_path / "bad.tif", values)
    with pytest.raises(QgsProcessingException, match=message):
        run("automesh:rastermesh", {"INPUT": tiff, "DEPTH_CONVENTION": 0, "SHORELINE_LEVEL": level,
                                    "OUTPUT_MESH": "memory:"})


@needs_gmsh
def test_rastermesh_quality_mesh_through_processing(automesh_provider, tmp_path):
    tiff = write_tiff(tmp_path / "bay.tif", bay())
    result, context = run("automesh:rastermesh", {"INPUT": tiff, "DEPTH_CONVENTION": 0, "NODES": 1, "ELEMENT_SIZE": 40.0,
                                                  "OUTPUT_MESH": "memory:"})
    mesh = layer_of(result, "OUTPUT_MESH", context)
    angles = np.array([f["min_angle"] for f in mesh.getFeatures()])
    assert (angles >= 25).mean() >= 0.99 and angles.min() > 10


def soundings_grid():
    x, y = np.meshgrid(np.arange(0, 1001, 25.0), np.arange(0, 1001, 25.0))
    rng = np.random.default_rng(2)
    xy = np.column_stack([x.ravel(), y.ravel()]) + rng.normal(0, 2.0, (x.size, 2)) + [X0, Y0]
    return np.column_stack([xy, 4.0 + 0.001 * (xy[:, 0] - X0)])


def test_land_polygons_drop_the_soundings_on_land_through_generatemesh(automesh_provider):
    land = polygon_layer([f"Polygon(({X0 + 300} {Y0 + 300}, {X0 + 600} {Y0 + 300}, {X0 + 600} {Y0 + 700}, "
                          f"{X0 + 300} {Y0 + 700}, {X0 + 300} {Y0 + 300}))"])
    result, context = run("automesh:generatemesh", {"INPUT": memory_points(soundings_grid()), "LAND": land,
                                                    "OUTPUT_MESH": "memory:", "OUTPUT_DROPPED": "memory:"})
    dropped = layer_of(result, "OUTPUT_DROPPED", context)
    reasons = [f["reason"] for f in dropped.getFeatures()]
    assert len(reasons) > 100 and set(reasons) == {"on land (inside LAND or outside WATER)"}
    assert result["NODE_COUNT"] + result["DROPPED_COUNT"] == soundings_grid().shape[0]


def test_land_as_lines_and_invalid_land_are_refused(automesh_provider):
    points = memory_points(soundings_grid())
    lines = polygon_layer([f"LineString({X0} {Y0}, {X0 + 500} {Y0 + 500})"], kind="LineString")
    with pytest.raises(QgsProcessingException, match="LAND layer must hold polygons"):
        run("automesh:generatemesh", {"INPUT": points, "LAND": lines, "OUTPUT_MESH": "memory:"})
    bow_tie = polygon_layer([f"Polygon(({X0} {Y0}, {X0 + 500} {Y0 + 500}, {X0 + 500} {Y0}, {X0} {Y0 + 500}, "
                             f"{X0} {Y0}))"])
    context = QgsProcessingContext()
    context.setInvalidGeometryCheck(context.invalidGeometryCheck().__class__(0))  # "do not filter"
    with pytest.raises(QgsProcessingException, match="Fix geometries"):
        import processing

        processing.run("automesh:generatemesh", {"INPUT": points, "WATER": bow_tie, "OUTPUT_MESH": "memory:"},
                       context=context, feedback=QgsProcessingFeedback())


@needs_cdt
def test_breaklines_through_generatemesh_and_the_step_algorithm(automesh_provider):
    points = memory_points(soundings_grid())
    line = polygon_layer([f"LineStringZ({X0 + 100} {Y0 + 130} 2.5, {X0 + 870} {Y0 + 820} 2.5)"], kind="LineStringZ")
    result, context = run("automesh:generatemesh", {"INPUT": points, "BREAKLINES": line, "OUTPUT_MESH": "memory:",
                                                    "OUTPUT_NODES": "memory:"})
    nodes = layer_of(result, "OUTPUT_NODES", context)
    on_line = [f for f in nodes.getFeatures() if f["input_row"] is None or str(f["input_row"]) == "NULL"]
    assert len(on_line) >= 30 and all(abs(f["z"] - 2.5) < 1e-9 for f in on_line)
    boundary = polygon_layer([f"Polygon(({X0 - 10} {Y0 - 10}, {X0 + 1010} {Y0 - 10}, {X0 + 1010} {Y0 + 1010}, "
                              f"{X0 - 10} {Y0 + 1010}, {X0 - 10} {Y0 - 10}))"])
    steps, _ = run("automesh:meshwithinboundary", {"INPUT": points, "BOUNDARY": boundary, "BREAKLINES": line,
                                                   "OUTPUT_MESH": "memory:"})
    assert steps["NODE_COUNT"] > soundings_grid().shape[0]


def test_breaklines_with_the_raster_cell_mesh_are_refused(automesh_provider, tmp_path):
    from qgis.core import QgsApplication

    algorithm = QgsApplication.processingRegistry().algorithmById("automesh:rastermesh")
    line = polygon_layer([f"LineString({X0} {Y0}, {X0 + 500} {Y0 - 500})"], kind="LineString")
    ok, message = algorithm.checkParameterValues({"INPUT": write_tiff(tmp_path / "b.tif", bay()), "NODES": 0,
                                                  "DEPTH_CONVENTION": 0,
                                                  "BREAKLINES": line, "OUTPUT_MESH": "memory:"},
                                                 QgsProcessingContext())
    assert not ok and "NODES=1" in message


def test_rastermesh_reads_elevations_by_default(automesh_provider, tmp_path):
    depths = write_tiff(tmp_path / "depths.tif", bay())
    elevations = write_tiff(tmp_path / "elevations.tif", -bay())
    by_depth, _ = run("automesh:rastermesh", {"INPUT": depths, "DEPTH_CONVENTION": 0, "OUTPUT_MESH": "memory:"})
    by_default, _ = run("automesh:rastermesh", {"INPUT": elevations, "OUTPUT_MESH": "memory:"})
    assert by_default["ELEMENT_COUNT"] == by_depth["ELEMENT_COUNT"] > 0


def chart_layers(tmp_path):
    """The chart-like case of tools/charts.py at X0, Y0: its soundings, LAND and a DEM of the bay's
    southern half (elevations: 5 m deep) as a GeoTIFF."""
    import charts

    case = charts.chart()
    xyz = case.xyz + [X0, Y0, 0.0]
    land = polygon_layer([shapely_wkt(shapely.affinity.translate(case.land, X0, Y0))])
    dem = np.full((80, 100), np.nan)
    dem[40:, :] = -5.0  # rows run north to south: the southern half, 4 km of it
    return case, xyz, land, write_tiff(tmp_path / "dem.tif", dem, x0=X0, y0=Y0 + 8000.0, cell=100.0)


def mesh_area(layer):
    """The union of a mesh layer's elements, as shapely."""
    return shapely.union_all([shapely.force_2d(shapely.from_wkb(bytes(f.geometry().asWkb()))) for f in layer.getFeatures()])


def shapely_wkt(geometry):
    return shapely.to_wkt(geometry, rounding_precision=-1)


@needs_gmsh
def test_the_shoreline_water_meshed_with_depths_from_every_source_through_generatemesh(automesh_provider, tmp_path):
    from .helpers import LogRecorder

    case, xyz, land, dem = chart_layers(tmp_path)
    extent = polygon_layer([shapely_wkt(shapely.box(X0, Y0 + 1000.0, X0 + 10000.0, Y0 + 8000.0))])
    log = LogRecorder()
    result, context = run("automesh:generatemesh", {
        "INPUT": memory_points(xyz), "LAND": land, "EXTENT": extent, "DEPTH_RASTER": dem, "NODES": 1,
        "ELEMENT_SIZE": case.element_size, "OUTPUT_MESH": "memory:", "OUTPUT_DROPPED": "memory:",
        "OUTPUT_NODES": "memory:"}, feedback=log)
    nodes = list(layer_of(result, "OUTPUT_NODES", context).getFeatures())
    sources = {f["depth_source"] for f in nodes}
    assert {"soundings_linear", "raster", "shore"} <= sources <= {"soundings_linear", "soundings_mean", "raster",
                                                                 "shore", "across_gap", "nearest"}
    from_dem = [f for f in nodes if f["depth_source"] == "raster"]
    assert all(abs(f["z"] - 5.0) < 1e-6 and f["data_distance"] == 0.0 for f in from_dem)
    assert all(f["data_distance"] >= 0.0 for f in nodes)
    reasons = {f["reason"] for f in layer_of(result, "OUTPUT_DROPPED", context).getFeatures()}
    assert reasons == {"outside the model area (EXTENT)"}, "the soundings south of the EXTENT, and no other"
    assert any(line.startswith("model area: the EXTENT given") for line in log.infos)
    assert any("more than 5 elements from any data" in line for line in log.warnings)


def test_a_depth_raster_with_the_soundings_as_nodes_is_said_to_be_unused(automesh_provider, tmp_path):
    from .helpers import LogRecorder

    _, xyz, land, dem = chart_layers(tmp_path)
    log = LogRecorder()
    run("automesh:generatemesh", {"INPUT": memory_points(xyz), "LAND": land, "DEPTH_RASTER": dem,
                                  "OUTPUT_MESH": "memory:"}, feedback=log)
    assert any("DEPTH_RASTER is read with NODES=1 only" in line for line in log.infos)


@needs_gmsh
def test_a_topobathy_depth_raster_gives_the_shore_when_no_shoreline_is_given(automesh_provider, tmp_path):
    import charts

    case = charts.chart()
    xyz = case.xyz + [X0, Y0, 0.0]
    cell = 50.0
    west, south, east, north = shapely.bounds(case.water)
    r, c = np.mgrid[0:int((north - south) / cell) + 20, 0:int((east - west) / cell) + 20]
    x, y = west - 10 * cell + (c + 0.5) * cell, north + 10 * cell - (r + 0.5) * cell
    distance = shapely.distance(case.land.boundary, shapely.points(x.ravel(), y.ravel())).reshape(x.shape)
    on_land = shapely.contains_xy(case.land, x, y)
    elevation = np.where(on_land, distance, -distance) * 0.01  # a metre per 100 m from the shore
    dem = write_tiff(tmp_path / "topobathy.tif", elevation, x0=X0 + west - 10 * cell, y0=Y0 + north + 10 * cell,
                     cell=cell)
    parameters = {"INPUT": memory_points(xyz), "DEPTH_RASTER": dem, "NODES": 1, "ELEMENT_SIZE": case.element_size,
                  "OUTPUT_MESH": "memory:", "OUTPUT_NODES": "memory:"}
    log = LogRecorder()
    result, context = run("automesh:generatemesh", parameters, feedback=log)
    assert any("is the LAND, as no WATER or LAND is given" in line for line in log.infos)
    land = shapely.affinity.translate(case.land, X0, Y0)
    meshed = mesh_area(layer_of(result, "OUTPUT_MESH", context))
    assert shapely.area(shapely.intersection(meshed, land)) < 0.002 * meshed.area
    nodes = list(layer_of(result, "OUTPUT_NODES", context).getFeatures())
    xy = np.array([[f.geometry().asPoint().x(), f.geometry().asPoint().y()] for f in nodes])
    # On the DEM's 0 m contour (within a cell of the true shore); where no sounding is near, the
    # DEM's depth there, about 0.
    on_shore = shapely.dwithin(land.boundary, shapely.points(xy), cell)
    from_dem = [abs(nodes[k]["z"]) for k in np.flatnonzero(on_shore) if nodes[k]["depth_source"] == "raster"]
    assert on_shore.sum() > 50 and len(from_dem) > 10 and max(from_dem) < 0.6
    depths_only, context = run("automesh:generatemesh", {**parameters, "DEPTH_RASTER_LAND": False})
    meshed_anyway = mesh_area(layer_of(depths_only, "OUTPUT_MESH", context))
    # Without it the soundings' outline is all there is: it stops short of the shore.
    assert meshed.area > 1.05 * meshed_anyway.area
    assert not any("is the LAND" in line for line in log.infos[len(log.infos):])
