"""automesh:generatemesh through processing.run, on memory layers and files of each provider."""

import math

import numpy as np
import pytest
from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsFeature,
    QgsGeometry,
    QgsPoint,
    QgsProcessingException,
    QgsProcessingFeedback,
    QgsProject,
    QgsVectorFileWriter,
    QgsVectorLayer,
)

from automesh.core import generate_mesh
from automesh.core import scatter as sc

from ..conftest import memory_points, random_xyz
from .helpers import SAMPLE_CSV, layer_of, sample_layer
from .helpers import generate as run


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


@pytest.mark.parametrize("target", [None, "EPSG:32615"])
def test_layer_without_crs_is_an_error_even_with_a_target_crs(automesh_provider, tmp_path, target):
    # TARGET_CRS is the CRS to mesh in: it cannot say what CRS the data are in.
    layer = memory_points(random_xyz(30), crs=None)
    layer.setCrs(QgsCoordinateReferenceSystem())
    extra = {"TARGET_CRS": target} if target else {}
    with pytest.raises(QgsProcessingException, match="has no CRS; set the CRS its coordinates are in, in the "
                                                     "layer's properties .*TARGET_CRS is the CRS to mesh in"):
        run({"INPUT": layer, "OUTPUT_ADH": str(tmp_path / "m.2dm"), **extra})
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("target", [None, "EPSG:32615"])
def test_degrees_labelled_as_metres_are_refused_before_any_file(automesh_provider, tmp_path, target):
    xyz = lonlat_points_near(-94.0, 29.0)
    layer = memory_points(xyz, crs="EPSG:32615")
    extra = {"TARGET_CRS": target} if target else {}
    with pytest.raises(QgsProcessingException, match="coordinates all lie within \\+-180 and \\+-90 and span 0.0[0-9]+ "
                                                     "metres of its CRS EPSG:32615: they look like longitudes"):
        run({"INPUT": layer, "OUTPUT_MESH": str(tmp_path / "m.gpkg"), "OUTPUT_ADH": str(tmp_path / "m.2dm"), **extra})
    assert not list(tmp_path.iterdir())


def lonlat_points_near(lon, lat, n=300):
    xyz = random_xyz(n, seed=4)
    return np.column_stack([lon + xyz[:, 0] / 1000 * 0.05, lat + xyz[:, 1] / 1000 * 0.05, xyz[:, 2]])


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


