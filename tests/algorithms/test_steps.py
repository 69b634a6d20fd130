"""The step algorithms and the AdH algorithms through processing.run."""

import numpy as np
import pytest
from qgis.core import (
    QgsFeature,
    QgsGeometry,
    QgsMeshLayer,
    QgsProcessingException,
    QgsVectorLayer,
)

from automesh.core import adh, generate_mesh

from ..conftest import memory_points, random_xyz
from .helpers import as_layer, run


def mesh_table(layer):
    return sorted((int(f["element_id"]), int(f["n1"]), int(f["n2"]), int(f["n3"])) for f in layer.getFeatures())


@pytest.fixture
def points():
    return random_xyz(500, seed=31, offset=(583000.0, 4507000.0))


def test_boundary_then_mesh_within_it_equals_generatemesh(automesh_provider, points):
    layer = memory_points(points)
    boundary, context = run("automesh:detectboundary", {"INPUT": layer, "OUTPUT": "memory:"})
    polygon = as_layer(boundary["OUTPUT"], context)
    assert polygon.featureCount() == 1
    steps, context2 = run("automesh:meshwithinboundary", {"INPUT": layer, "BOUNDARY": polygon,
                                                          "OUTPUT_MESH": "memory:", "OUTPUT_DROPPED": "memory:"})
    whole, context3 = run("automesh:generatemesh", {"INPUT": layer, "OUTPUT_BOUNDARY": "memory:",
                                                    "OUTPUT_MESH": "memory:", "OUTPUT_DROPPED": "memory:"})
    assert mesh_table(as_layer(steps["OUTPUT_MESH"], context2)) == mesh_table(as_layer(whole["OUTPUT_MESH"], context3))
    assert boundary["BOUNDARY_NODE_COUNT"] == len(generate_mesh(points).boundary_nodes)


def test_hand_drawn_boundary_drops_the_nodes_outside(automesh_provider, points):
    layer = memory_points(points)
    drawn = QgsVectorLayer("Polygon?crs=EPSG:32618", "drawn", "memory")
    feature = QgsFeature()
    feature.setGeometry(QgsGeometry.fromWkt("Polygon ((583200 4507200, 583800 4507200, 583800 4507800, 583200 4507200))"))
    drawn.dataProvider().addFeatures([feature])
    result, context = run("automesh:meshwithinboundary", {"INPUT": layer, "BOUNDARY": drawn, "FILTER": 1,
                                                          "OUTPUT_MESH": "memory:", "OUTPUT_DROPPED": "memory:"})
    dropped = as_layer(result["OUTPUT_DROPPED"], context)
    assert result["NODE_COUNT"] + result["DROPPED_COUNT"] == points.shape[0]
    assert {f["reason"] for f in dropped.getFeatures()} >= {"outside the boundary polygon"}


def test_empty_boundary_layer_is_an_error(automesh_provider, points):
    drawn = QgsVectorLayer("Polygon?crs=EPSG:32618", "drawn", "memory")
    with pytest.raises(QgsProcessingException, match="has no polygon"):
        run("automesh:meshwithinboundary", {"INPUT": memory_points(points), "BOUNDARY": drawn,
                                            "OUTPUT_MESH": "memory:", "OUTPUT_DROPPED": "memory:"})


def test_export_then_import_round_trip(automesh_provider, points, tmp_path):
    layer = memory_points(points)
    whole, context = run("automesh:generatemesh", {"INPUT": layer, "OUTPUT_BOUNDARY": "memory:",
                                                   "OUTPUT_MESH": "memory:", "OUTPUT_DROPPED": "memory:"})
    mesh_layer = as_layer(whole["OUTPUT_MESH"], context)
    target = tmp_path / "base.3dm"
    exported, _ = run("automesh:exportadh", {"INPUT": mesh_layer, "WATER_SURFACE": 1.0, "OUTPUT": str(target)})
    assert exported["OUTPUT"] == str(target)
    assert exported["HOTSTART"].endswith("base.hot") and exported["BOUNDARY_CONDITIONS"].endswith("base.bc")
    written = adh.read(target)
    assert written.triangles.shape[0] == whole["ELEMENT_COUNT"]
    np.testing.assert_allclose(written.nodes[:, 2], -points[written_order(points, written), 2])
    mdal = QgsMeshLayer(str(target), "base", "mdal")
    assert mdal.isValid()
    assert mdal.dataProvider().vertexCount() == written.nodes.shape[0]
    assert mdal.dataProvider().faceCount() == written.triangles.shape[0]
    back, context = run("automesh:importadh", {"INPUT": str(target), "OUTPUT_MESH": "memory:", "OUTPUT_NODES": "memory:"})
    assert back["NODE_COUNT"] == written.nodes.shape[0] and back["ELEMENT_COUNT"] == written.triangles.shape[0]
    imported = as_layer(back["OUTPUT_MESH"], context)
    assert imported.crs().authid() == "EPSG:32618", "CRS taken from the .prj"
    assert mesh_table(imported) == mesh_table(mesh_layer)


def written_order(points, written):
    lookup = {tuple(p): i for i, p in enumerate(points[:, :2].tolist())}
    return [lookup[tuple(p)] for p in written.nodes[:, :2].tolist()]


def test_export_of_a_layer_in_degrees_is_refused(automesh_provider, tmp_path):
    layer = QgsVectorLayer("PolygonZ?crs=EPSG:4326", "tri", "memory")
    feature = QgsFeature()
    feature.setGeometry(QgsGeometry.fromWkt("PolygonZ ((0 0 1, 1 0 1, 0 1 1, 0 0 1))"))
    layer.dataProvider().addFeatures([feature])
    with pytest.raises(QgsProcessingException, match="in degrees"):
        run("automesh:exportadh", {"INPUT": layer, "OUTPUT": str(tmp_path / "x.2dm")})
    assert not list(tmp_path.iterdir())


def test_export_of_a_triangle_layer_without_ids(automesh_provider, tmp_path):
    layer = QgsVectorLayer("PolygonZ?crs=EPSG:32618", "tri", "memory")
    features = []
    for wkt in ("PolygonZ ((0 0 1, 10 0 2, 0 10 3, 0 0 1))", "PolygonZ ((10 0 2, 10 10 4, 0 10 3, 10 0 2))"):
        feature = QgsFeature()
        feature.setGeometry(QgsGeometry.fromWkt(wkt))
        features.append(feature)
    layer.dataProvider().addFeatures(features)
    run("automesh:exportadh", {"INPUT": layer, "OUTPUT": str(tmp_path / "two.2dm")})
    written = adh.read(tmp_path / "two.2dm")
    assert written.nodes.shape == (4, 3) and written.triangles.shape == (2, 3)
    assert len(written.rings) == 1
    assert [name for _, name in adh.parse_2dm(tmp_path / "two.2dm")[3]] == ["boundary_1"]


def test_import_of_a_broken_file_says_which_line(automesh_provider, tmp_path):
    bad = tmp_path / "bad.2dm"
    bad.write_text("MESH2D\nND 1 0 0 x\n")
    with pytest.raises(QgsProcessingException, match="line 2"):
        run("automesh:importadh", {"INPUT": str(bad), "OUTPUT_MESH": "memory:", "OUTPUT_NODES": "memory:"})


def test_export_renumbers_for_bandwidth_unless_asked_to_keep_the_ids(automesh_provider, points, tmp_path):
    from automesh.core.topology import bandwidth

    layer = memory_points(points[np.random.default_rng(4).permutation(points.shape[0])])
    whole, context = run("automesh:generatemesh", {"INPUT": layer, "NUMBERING": 1, "OUTPUT_BOUNDARY": "memory:",
                                                   "OUTPUT_MESH": "memory:", "OUTPUT_DROPPED": "memory:"})
    mesh_layer = as_layer(whole["OUTPUT_MESH"], context)
    run("automesh:exportadh", {"INPUT": mesh_layer, "OUTPUT": str(tmp_path / "kept.2dm"), "NUMBERING": 1})
    run("automesh:exportadh", {"INPUT": mesh_layer, "OUTPUT": str(tmp_path / "bandwidth.2dm")})
    kept, numbered = adh.read(tmp_path / "kept.2dm"), adh.read(tmp_path / "bandwidth.2dm")
    assert sorted(map(tuple, (kept.triangles + 1).tolist())) == sorted(row[1:] for row in mesh_table(mesh_layer)), \
        "NUMBERING=1 keeps the layer's n1, n2, n3"
    assert bandwidth(numbered.triangles) < bandwidth(kept.triangles) / 5
