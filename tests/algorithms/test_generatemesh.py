"""automesh:generatemesh through processing.run, on memory layers and files of each provider."""

import math

import numpy as np
import pytest
from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsFeature,
    QgsGeometry,
    QgsPoint,
    QgsProcessingContext,
    QgsProcessingException,
    QgsProcessingFeedback,
    QgsProject,
    QgsVectorFileWriter,
    QgsVectorLayer,
)

from automesh.core import generate_mesh
from automesh.core import scatter as sc

from ..conftest import ROOT, memory_points, random_xyz

SAMPLE_CSV = ROOT / "samples" / "harbour.csv"


def sample_layer():
    uri = f"file://{SAMPLE_CSV}?type=csv&delimiter=,&xField=lon&yField=lat&crs=EPSG:4326"
    layer = QgsVectorLayer(uri, "harbour", "delimitedtext")
    assert layer.isValid()
    return layer


def run(parameters, context=None, feedback=None):
    import processing

    defaults = {"OUTPUT_BOUNDARY": "memory:", "OUTPUT_MESH": "memory:", "OUTPUT_DROPPED": "memory:"}
    context = context or QgsProcessingContext()
    context.setProject(QgsProject.instance())
    return processing.run("automesh:generatemesh", {**defaults, **parameters}, context=context,
                          feedback=feedback or QgsProcessingFeedback()), context


def layer_of(result, key, context):
    value = result[key]
    return value if isinstance(value, QgsVectorLayer) else context.getMapLayer(value)


@pytest.fixture
def projected_xyz():
    return random_xyz(600, seed=21, offset=(583000.0, 4507000.0))


def test_memory_pointz_layer_gives_the_core_mesh(automesh_provider, projected_xyz):
    layer = memory_points(projected_xyz)
    result, context = run({"INPUT": layer})
    expected = generate_mesh(projected_xyz)
    assert result["NODE_COUNT"] == expected.nodes.shape[0]
    assert result["ELEMENT_COUNT"] == expected.triangles.shape[0]
    assert result["DROPPED_COUNT"] == 0
    assert result["OUTPUT_CRS"] == "EPSG:32618"
    mesh = layer_of(result, "OUTPUT_MESH", context)
    assert mesh.featureCount() == expected.triangles.shape[0]
    assert mesh.crs().authid() == "EPSG:32618"
    names = [f.name() for f in mesh.fields()]
    assert names[:7] == ["element_id", "n1", "n2", "n3", "material", "area", "min_angle"]
    ids = set()
    for feature in mesh.getFeatures():
        ids.update(int(feature[k]) for k in ("n1", "n2", "n3"))
        assert feature.geometry().constGet().is3D()
    assert ids == set(range(1, expected.nodes.shape[0] + 1))
    boundary = layer_of(result, "OUTPUT_BOUNDARY", context)
    assert boundary.featureCount() == 1 and boundary.crs().authid() == "EPSG:32618"
    assert boundary.getFeature(1).geometry().isGeosValid()


def test_depth_from_a_field_and_the_paper_filter(automesh_provider, projected_xyz):
    layer = memory_points(projected_xyz, with_z=False, depth_field="depth")
    result, context = run({"INPUT": layer, "Z_FIELD": "depth", "FILTER": 0})
    expected = generate_mesh(projected_xyz, filter="boundary-nodes")
    assert result["ELEMENT_COUNT"] == expected.triangles.shape[0]
    assert result["DROPPED_COUNT"] == expected.dropped_rows.size > 0, "the paper's filter drops nodes here"
    dropped = layer_of(result, "OUTPUT_DROPPED", context)
    assert dropped.featureCount() == expected.dropped_rows.size
    for feature in dropped.getFeatures():
        assert feature["reason"] == sc.NO_ELEMENT
        assert projected_xyz[feature["node_id"] - 1, 2] == pytest.approx(feature["z"])


def write_layer(layer, path, driver):
    options = QgsVectorFileWriter.SaveVectorOptions()
    options.driverName = driver
    writer = getattr(QgsVectorFileWriter, "writeAsVectorFormatV3", None)
    if writer is not None:
        error = writer(layer, str(path), QgsProject.instance().transformContext(), options)[0]
    else:
        error = QgsVectorFileWriter.writeAsVectorFormatV2(layer, str(path), QgsProject.instance().transformContext(), options)[0]
    assert error == QgsVectorFileWriter.NoError
    return str(path)


@pytest.mark.parametrize("driver, suffix", [("GPKG", ".gpkg"), ("ESRI Shapefile", ".shp")])
def test_files_of_each_provider(automesh_provider, tmp_path, driver, suffix):
    source = sample_layer()
    path = write_layer(source, tmp_path / f"harbour{suffix}", driver)
    result, _ = run({"INPUT": path, "Z_FIELD": "depth"})
    csv_result, _ = run({"INPUT": source, "Z_FIELD": "depth"})
    assert result["OUTPUT_CRS"] == csv_result["OUTPUT_CRS"] == "EPSG:32618"
    assert result["ELEMENT_COUNT"] == csv_result["ELEMENT_COUNT"] > 6000
    assert result["NODE_COUNT"] + result["DROPPED_COUNT"] == 3768


def test_csv_uri_as_qgis_process_gets_it(automesh_provider):
    uri = f"delimitedtext://file://{SAMPLE_CSV}?type=csv&delimiter=,&xField=lon&yField=lat&crs=EPSG:4326"
    result, _ = run({"INPUT": uri, "Z_FIELD": "depth"})
    assert result["NODE_COUNT"] == 3768 and result["DROPPED_COUNT"] == 0


def test_multipoint_features_give_a_node_per_part(automesh_provider, projected_xyz):
    layer = QgsVectorLayer("MultiPointZ?crs=EPSG:32618", "multi", "memory")
    features = []
    for chunk in np.array_split(projected_xyz, 60):
        feature = QgsFeature()
        wkt = "MultiPointZ (" + ", ".join(f"({x} {y} {z})" for x, y, z in chunk) + ")"
        feature.setGeometry(QgsGeometry.fromWkt(wkt))
        features.append(feature)
    layer.dataProvider().addFeatures(features)
    result, _ = run({"INPUT": layer})
    assert result["NODE_COUNT"] == projected_xyz.shape[0]


def lonlat_layer(lon0, lat0, n=400, crs="EPSG:4326", span=0.05):
    xyz = random_xyz(n, seed=4)
    xyz[:, 0] = lon0 + xyz[:, 0] / 1000 * span
    xyz[:, 1] = lat0 + xyz[:, 1] / 1000 * span
    return memory_points(xyz, crs=crs)


@pytest.mark.parametrize("lon0, lat0, expected", [
    (-72.5, 40.7, "EPSG:32618"),    # WGS 84, north
    (-77.1, -12.05, "EPSG:32718"),  # WGS 84, south
    (-72.02, 40.7, "EPSG:32619"),   # straddles 72 W, centre just east of it
    (-72.04, 40.7, "EPSG:32618"),   # straddles 72 W, centre just west of it
])
def test_utm_zone_chosen_for_geographic_input(automesh_provider, lon0, lat0, expected):
    result, context = run({"INPUT": lonlat_layer(lon0, lat0)})
    assert result["OUTPUT_CRS"] == expected
    assert layer_of(result, "OUTPUT_MESH", context).crs().authid() == expected


def test_projected_crs_in_feet_is_meshed_in_utm(automesh_provider):
    xyz = random_xyz(300, seed=9, offset=(1000000.0, 200000.0), scale=5000.0)  # NY Long Island, US feet
    result, context = run({"INPUT": memory_points(xyz, crs="EPSG:2263")})
    assert result["OUTPUT_CRS"] == "EPSG:32618"


def test_projected_metres_input_is_kept(automesh_provider, projected_xyz):
    result, _ = run({"INPUT": memory_points(projected_xyz, crs="EPSG:26918")})
    assert result["OUTPUT_CRS"] == "EPSG:26918"


def test_explicit_target_crs_is_used(automesh_provider):
    result, context = run({"INPUT": lonlat_layer(-72.5, 40.7), "TARGET_CRS": "EPSG:32619"})
    assert result["OUTPUT_CRS"] == "EPSG:32619"


def null_and_empty_layer(xyz):
    layer = memory_points(xyz, with_z=False, depth_field="depth")
    feature_null = QgsFeature(layer.fields())
    feature_null.setAttributes([1.0])
    feature_empty = QgsFeature(layer.fields())
    feature_empty.setGeometry(QgsGeometry.fromWkt("MultiPoint EMPTY"))
    feature_empty.setAttributes([2.0])
    layer.dataProvider().addFeatures([feature_null, feature_empty])
    return layer


def test_null_geometries_and_null_depths_are_reported_as_dropped(automesh_provider, projected_xyz):
    xyz = projected_xyz.copy()
    xyz[[3, 8], 2] = np.nan
    layer = null_and_empty_layer(xyz)
    result, context = run({"INPUT": layer, "Z_FIELD": "depth"})
    dropped = layer_of(result, "OUTPUT_DROPPED", context)
    reasons = [f["reason"] for f in dropped.getFeatures()]
    assert reasons.count(sc.NO_DEPTH) == 2
    assert reasons.count(sc.NO_GEOMETRY) == 2
    assert result["NODE_COUNT"] + result["DROPPED_COUNT"] == xyz.shape[0] + 2


def points_layer(coords, crs="EPSG:32618"):
    return memory_points(np.asarray(coords, dtype=float), crs=crs)


def polygon_layer():
    layer = QgsVectorLayer("Polygon?crs=EPSG:32618", "poly", "memory")
    feature = QgsFeature()
    feature.setGeometry(QgsGeometry.fromWkt("Polygon ((0 0, 1 0, 1 1, 0 0))"))
    layer.dataProvider().addFeatures([feature])
    return layer


def text_field_layer():
    from qgis.core import QgsField

    from automesh.algorithms.compat import FIELD_STRING

    layer = QgsVectorLayer("Point?crs=EPSG:32618", "text", "memory")
    layer.dataProvider().addAttributes([QgsField("depth", FIELD_STRING)])
    layer.updateFields()
    feature = QgsFeature(layer.fields())
    feature.setGeometry(QgsGeometry(QgsPoint(1, 2)))
    feature.setAttributes(["deep"])
    layer.dataProvider().addFeatures([feature])
    return layer


@pytest.mark.parametrize("make, extra, words", [
    (lambda: points_layer(np.zeros((0, 3))), {}, "no points"),
    (lambda: points_layer([[0, 0, 1], [1, 0, 1], [float("nan"), 5, 1]]), {}, "only 2 usable point(s)"),
    (lambda: points_layer([[0, 0, 1], [10, 10, 2]]), {}, "at least three depth points"),
    (lambda: points_layer([[0, 0, 1], [10, 10, 2], [20, 20, 3], [30, 30, 1]]), {}, "one straight line"),
    (lambda: points_layer([[0, 0, 1], [0, 0, 2], [0, 0, 3]]), {}, "at least three"),
    (polygon_layer, {}, "not a point layer"),
    (lambda: memory_points(random_xyz(20), with_z=False), {}, "no Z value and no depth field"),
    (text_field_layer, {"Z_FIELD": "depth"}, "not numeric"),
    (lambda: points_layer(random_xyz(20)), {"TARGET_CRS": "EPSG:4326"}, "is in degrees"),
    (lambda: lonlat_layer(10.0, 84.5), {}, "polar stereographic"),
    (lambda: memory_points(random_xyz(20), with_z=False, depth_field="depth"), {"Z_FIELD": "nope"}, "not in the input layer"),
    (lambda: points_layer([[583000, 4507000, 1]]), {}, "at least three"),
    (lambda: points_layer([[0, 0, 1], [1, 0, 1], [float("inf"), 5, 1]]), {}, "non-finite"),
    (lambda: points_layer([[0, 0, 1], [1, 0, 1], [1e300, 5, 1]]), {}, "not map coordinates"),
    (lambda: points_layer([[0, 0, 1], [1, 0, 1], [1e300, 5, 1]], crs="EPSG:4326"), {}, "not longitudes and latitudes"),
    (lambda: memory_points(np.column_stack([random_xyz(30)[:, :2], np.full(30, np.nan)]), with_z=False,
                           depth_field="depth"), {"Z_FIELD": "depth"}, "no node has a depth"),
    (lambda: lonlat_layer(10.0, -81.0), {}, "polar stereographic"),
])
def test_bad_input_gets_a_clear_processing_exception(automesh_provider, make, extra, words):
    with pytest.raises(QgsProcessingException) as error:
        run({"INPUT": make(), **extra})
    assert words in str(error.value)


def test_layer_without_crs_is_an_error(automesh_provider):
    layer = memory_points(random_xyz(30), crs=None)
    layer.setCrs(QgsCoordinateReferenceSystem())
    with pytest.raises(QgsProcessingException, match="has no CRS"):
        run({"INPUT": layer})


def test_metres_labelled_as_degrees_is_an_error(automesh_provider):
    layer = memory_points(random_xyz(30, offset=(583000.0, 4507000.0)), crs="EPSG:4326")
    with pytest.raises(QgsProcessingException, match="not longitudes and latitudes"):
        run({"INPUT": layer})


def test_cancelled_run_raises_and_writes_nothing(automesh_provider, tmp_path, projected_xyz):
    feedback = QgsProcessingFeedback()
    feedback.cancel()
    target = tmp_path / "m.2dm"
    with pytest.raises(QgsProcessingException, match="cancelled"):
        run({"INPUT": memory_points(projected_xyz), "OUTPUT_ADH": str(target)}, feedback=feedback)
    assert not target.exists()


def test_adh_output_is_written_and_loaded_as_a_mesh_layer(automesh_provider, tmp_path, projected_xyz):
    target = tmp_path / "run.2dm"
    result, context = run({"INPUT": memory_points(projected_xyz), "OUTPUT_ADH": str(target)})
    assert result["OUTPUT_ADH"] == str(target)
    for suffix in (".2dm", ".hot", ".bc", ".prj"):
        assert target.with_suffix(suffix).exists()
    assert str(target) in context.layersToLoadOnCompletion()
    from qgis.core import QgsMeshLayer

    layer = QgsMeshLayer(str(target), "run", "mdal")
    assert layer.isValid()
    details = context.layersToLoadOnCompletion()[str(target)]
    details.postProcessor().postProcessLayer(layer, context, QgsProcessingFeedback())
    assert layer.crs().authid() == "EPSG:32618"


def test_progress_reaches_100_and_log_has_counts(automesh_provider, projected_xyz):
    class Recorder(QgsProcessingFeedback):
        def __init__(self):
            super().__init__()
            self.progress, self.infos = [], []
            self.progressChanged.connect(self.progress.append)

        def pushInfo(self, info):  # noqa: N802
            self.infos.append(info)

    feedback = Recorder()
    run({"INPUT": memory_points(projected_xyz)}, feedback=feedback)
    assert max(feedback.progress) == pytest.approx(100, abs=1e-6)
    assert any(line.startswith("mesh:") and "elements" in line for line in feedback.infos)
    assert any("done in" in line for line in feedback.infos)
    assert not any(math.isnan(v) for v in feedback.progress)


def test_help_describes_every_parameter(automesh_provider):
    alg = automesh_provider.algorithm("generatemesh")
    help_text = alg.shortHelpString()
    for parameter in alg.parameterDefinitions():
        assert parameter.name() in help_text, parameter.name()
    assert "CHETN-VI-47" in help_text and "10.21079/11681/26530" in help_text


def test_crs_of_layers_is_the_target(automesh_provider):
    result, context = run({"INPUT": lonlat_layer(-72.5, 40.7)})
    for key in ("OUTPUT_BOUNDARY", "OUTPUT_MESH", "OUTPUT_DROPPED"):
        assert layer_of(result, key, context).crs() == QgsCoordinateReferenceSystem("EPSG:32618")


def test_non_finite_points_are_reported_as_dropped(automesh_provider, projected_xyz):
    xyz = np.vstack([projected_xyz, [[np.nan, 4507100.0, 1.0], [np.inf, 4507100.0, 1.0]]])
    result, context = run({"INPUT": memory_points(xyz)})
    assert result["NODE_COUNT"] + result["DROPPED_COUNT"] == xyz.shape[0]
    reasons = [f["reason"] for f in layer_of(result, "OUTPUT_DROPPED", context).getFeatures()]
    assert reasons.count(sc.NO_GEOMETRY) == 2


def test_data_across_the_antimeridian_are_meshed_in_one_utm_zone(automesh_provider):
    xyz = random_xyz(400, seed=12)
    lon = 179.9 + xyz[:, 0] / 1000 * 0.2
    xyz[:, 0] = (lon + 180.0) % 360.0 - 180.0  # 179.9 .. -179.9
    xyz[:, 1] = -17.0 + xyz[:, 1] / 1000 * 0.2
    result, context = run({"INPUT": memory_points(xyz, crs="EPSG:4326")})
    assert result["OUTPUT_CRS"] in ("EPSG:32760", "EPSG:32701")
    assert result["NODE_COUNT"] == 400 and result["DROPPED_COUNT"] == 0


class LogRecorder(QgsProcessingFeedback):
    def __init__(self):
        super().__init__()
        self.infos = []

    def pushInfo(self, info):  # noqa: N802
        self.infos.append(info)


def test_the_log_names_the_engine_and_the_qhull_fallback_says_how_to_get_the_faster_one(automesh_provider, projected_xyz,
                                                                                        monkeypatch):
    from automesh.core import engine

    feedback = LogRecorder()
    run({"INPUT": memory_points(projected_xyz)}, feedback=feedback)
    expected = "PythonCDT" if engine.pythoncdt_version() else "scipy Qhull"
    assert any(line.startswith(f"triangulation ({expected}") for line in feedback.infos), feedback.infos
    monkeypatch.setattr(engine, "pythoncdt_version", lambda: None)
    feedback = LogRecorder()
    result, _ = run({"INPUT": memory_points(projected_xyz)}, feedback=feedback)
    line = next(line for line in feedback.infos if line.startswith("triangulation ("))
    assert "scipy Qhull; pip install pythoncdt" in line
    assert result["ELEMENT_COUNT"] == generate_mesh(projected_xyz).triangles.shape[0]


def gpkg_rows(path):
    layer = QgsVectorLayer(str(path), "m", "ogr")
    assert layer.isValid(), path
    rows = sorted((tuple(f.attributes()[1:]), f.geometry().asWkt(6)) for f in layer.getFeatures())
    return rows, layer


def test_a_geopackage_mesh_written_in_bulk_equals_what_the_sink_writes(automesh_provider, tmp_path, projected_xyz):
    from qgis.core import QgsProcessingOutputLayerDefinition

    bulk, _ = run({"INPUT": memory_points(projected_xyz), "OUTPUT_MESH": str(tmp_path / "bulk.gpkg")})
    # A layer name inside the file goes through QGIS's feature sink.
    sink_uri = f"ogr:dbname='{tmp_path / 'sink.gpkg'}' table=\"mesh\" (geom)"
    sink, _ = run({"INPUT": memory_points(projected_xyz), "OUTPUT_MESH": QgsProcessingOutputLayerDefinition(sink_uri)})
    assert bulk["OUTPUT_MESH"] == str(tmp_path / "bulk.gpkg")
    bulk_rows, layer = gpkg_rows(tmp_path / "bulk.gpkg")
    sink_rows, sink_layer = gpkg_rows(f"{tmp_path / 'sink.gpkg'}|layername=mesh")
    assert bulk_rows == sink_rows and len(bulk_rows) == bulk["ELEMENT_COUNT"]
    assert [f.name() for f in layer.fields()] == [f.name() for f in sink_layer.fields()]
    assert layer.crs().authid() == "EPSG:32618" and layer.wkbType() == sink_layer.wkbType()
    assert layer.extent() == sink_layer.extent()
    import sqlite3

    tables = {row[0] for row in sqlite3.connect(tmp_path / "bulk.gpkg").execute("SELECT name FROM sqlite_master")}
    assert "rtree_bulk_geom" in tables, "a small layer gets GDAL's R-tree"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "no temporary file left"


def test_a_bulk_geopackage_loads_on_completion_with_its_style(automesh_provider, tmp_path, projected_xyz):
    from qgis.core import QgsProcessingOutputLayerDefinition

    context = QgsProcessingContext()
    definition = QgsProcessingOutputLayerDefinition(str(tmp_path / "mesh.gpkg"), QgsProject.instance())
    definition.destinationName = "my mesh"
    result, context = run({"INPUT": memory_points(projected_xyz), "OUTPUT_MESH": definition}, context=context)
    details = context.layersToLoadOnCompletion()[str(tmp_path / "mesh.gpkg")]
    assert details.name == "my mesh" and details.postProcessor() is not None


SAMPLE_BOUNDARIES = ROOT / "samples" / "harbour_open_boundaries.geojson"


def test_open_boundaries_give_a_bc_that_passes_the_rules(automesh_provider, tmp_path):
    from ..adh_rules import check_bc

    feedback = LogRecorder()
    target = tmp_path / "harbour.2dm"
    result, _ = run({"INPUT": sample_layer(), "Z_FIELD": "depth", "OPEN_BOUNDARIES": str(SAMPLE_BOUNDARIES),
                     "DURATION": 2.0, "TIME_STEP": 20.0, "OUTPUT_ADH": str(target)}, feedback=feedback)
    from automesh.core import adh

    mesh = adh.read(target)
    found = check_bc(target.with_suffix(".bc").read_text(), mesh.materials, mesh.triangles)
    assert sorted(card for cards in found["opened"].values() for card in cards) == ["NB OVH", "NB VEL"]
    assert any("open boundary 'sea': tide" in line for line in feedback.infos)
    assert any("open boundary 'river': inflow" in line for line in feedback.infos)


def line_layer(wkts, fields=("kind",), values=(("tide",),), crs="EPSG:32618"):
    from qgis.core import QgsField

    from automesh.algorithms.compat import FIELD_STRING

    layer = QgsVectorLayer(f"LineString?crs={crs}", "lines", "memory")
    layer.dataProvider().addAttributes([QgsField(name, FIELD_STRING) for name in fields])
    layer.updateFields()
    features = []
    for wkt, row in zip(wkts, values):
        feature = QgsFeature(layer.fields())
        feature.setGeometry(QgsGeometry.fromWkt(wkt))
        feature.setAttributes(list(row))
        features.append(feature)
    layer.dataProvider().addFeatures(features)
    return layer


@pytest.mark.parametrize("make, words", [
    (polygon_layer, "must hold lines"),
    (lambda: line_layer(["LineString (0 0, 1 1)"], fields=("type",)), "needs a text field 'kind'"),
    (lambda: line_layer(["LineString (0 0, 10 0)"], values=(("tide",),)), "does not start and end near the mesh boundary"),
])
def test_bad_open_boundaries_get_a_clear_error(automesh_provider, tmp_path, projected_xyz, make, words):
    target = tmp_path / "m.2dm"
    with pytest.raises(QgsProcessingException, match=words):
        run({"INPUT": memory_points(projected_xyz), "OPEN_BOUNDARIES": make(), "OUTPUT_ADH": str(target)})
    assert not target.exists()


def test_the_nodes_output_maps_adh_ids_and_input_rows_both_ways(automesh_provider, tmp_path, projected_xyz):
    from automesh.core import adh

    shuffled = projected_xyz[np.random.default_rng(2).permutation(projected_xyz.shape[0])]
    target = tmp_path / "m.2dm"
    result, context = run({"INPUT": memory_points(shuffled), "OUTPUT_NODES": "memory:", "OUTPUT_ADH": str(target)})
    nodes = layer_of(result, "OUTPUT_NODES", context)
    written = adh.read(target)
    assert nodes.featureCount() == written.nodes.shape[0] == result["NODE_COUNT"]
    for feature in nodes.getFeatures():
        node, row = feature["node_id"], feature["input_row"]
        assert tuple(written.nodes[node - 1, :2]) == tuple(shuffled[row - 1, :2])
    from automesh.core.topology import bandwidth

    assert bandwidth(written.triangles) < 0.2 * written.nodes.shape[0], "numbered for bandwidth, not by input row"


def test_a_3dm_gets_its_faces_file_and_the_log_says_which_adh_reads_which(automesh_provider, tmp_path, projected_xyz):
    feedback = LogRecorder()
    run({"INPUT": memory_points(projected_xyz), "OUTPUT_ADH": str(tmp_path / "m.3dm")}, feedback=feedback)
    assert (tmp_path / "m.faces").read_text() == ""
    assert any("m.faces (empty)" in line and "BASE.2dm" in line for line in feedback.infos)


def _gmsh_missing():
    from automesh.core.remesh import gmsh_version

    return gmsh_version()[1] if gmsh_version()[0] is None else ""


needs_gmsh = pytest.mark.skipif(bool(_gmsh_missing()), reason=f"Gmsh cannot run here ({_gmsh_missing()})")


@needs_gmsh
def test_a_quality_mesh_gives_valid_layers_and_adh_files(automesh_provider, tmp_path):
    from qgis.core import QgsMeshLayer

    from automesh.core import adh

    from ..adh_rules import check_bc

    feedback = LogRecorder()
    target = tmp_path / "quality.2dm"
    result, context = run({"INPUT": sample_layer(), "Z_FIELD": "depth", "NODES": 1, "ELEMENT_SIZE": 60.0, "SNAP_TOLERANCE": 150.0,
                           "OPEN_BOUNDARIES": str(SAMPLE_BOUNDARIES), "OUTPUT_NODES": "memory:",
                           "OUTPUT_ADH": str(target)}, feedback=feedback)
    written = adh.read(target)
    assert written.triangles.shape[0] == result["ELEMENT_COUNT"] and written.nodes.shape[0] == result["NODE_COUNT"]
    check_bc(target.with_suffix(".bc").read_text(), written.materials, written.triangles)
    quality = triangle_quality_of(written)
    assert (quality >= 25).mean() >= 0.99
    nodes = layer_of(result, "OUTPUT_NODES", context)
    from qgis.core import NULL

    assert all(feature["input_row"] is None or feature["input_row"] == NULL for feature in nodes.getFeatures())
    soundings, _ = run({"INPUT": sample_layer(), "Z_FIELD": "depth"})
    assert result["DROPPED_COUNT"] == soundings["DROPPED_COUNT"], "soundings in the water are not dropped"
    assert any("soundings fed the depths" in line for line in feedback.infos)
    assert any(line.startswith("soundings mesh:") for line in feedback.infos)
    layer = QgsMeshLayer(str(target), "quality", "mdal")
    assert layer.isValid() and layer.dataProvider().faceCount() == result["ELEMENT_COUNT"]
    mesh_layer = layer_of(result, "OUTPUT_MESH", context)
    assert mesh_layer.crs().authid() == "EPSG:32618" and mesh_layer.featureCount() == result["ELEMENT_COUNT"]


def test_without_gmsh_a_quality_run_is_refused_with_the_install_command(automesh_provider, monkeypatch):
    from qgis.core import QgsApplication

    from automesh.core.remesh import gmsh_mesher

    monkeypatch.setenv("AUTOMESH_PYTHON", "/bin/false")
    gmsh_mesher.gmsh_version.cache_clear()
    try:
        algorithm = QgsApplication.processingRegistry().algorithmById("automesh:generatemesh")
        context = QgsProcessingContext()
        ok, message = algorithm.checkParameterValues({"INPUT": sample_layer(), "NODES": 1,
                                                      "OUTPUT_MESH": "memory:"}, context)
        assert not ok and "pip install gmsh" in message
        ok, _ = algorithm.checkParameterValues({"INPUT": sample_layer(), "NODES": 0, "OUTPUT_MESH": "memory:"},
                                               context)
        assert ok, "the soundings-as-nodes mesh needs no Gmsh"
        assert algorithm.canExecute()[0]
    finally:
        monkeypatch.delenv("AUTOMESH_PYTHON")
        gmsh_mesher.gmsh_version.cache_clear()


def triangle_quality_of(mesh):
    from automesh.core.mesh import triangle_quality

    return triangle_quality(mesh.nodes[:, :2], mesh.triangles)["min_angle"]

