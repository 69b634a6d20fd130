"""automesh:generatemesh's outputs: the log, GeoPackages written in bulk, open boundaries and
AdH files, the nodes map, the quality mesh."""

import re

import numpy as np
import pytest
from qgis.core import QgsFeature, QgsGeometry, QgsProcessingContext, QgsProcessingException, QgsProject, QgsVectorLayer

from automesh.core import generate_mesh

from ..conftest import memory_points, needs_gmsh, random_xyz
from .helpers import SAMPLE_BOUNDARIES, LogRecorder, layer_of, sample_layer
from .helpers import generate as run
from .test_generatemesh import polygon_layer


@pytest.fixture
def projected_xyz():
    return random_xyz(600, seed=21, offset=(583000.0, 4507000.0))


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
    sea = next(line for line in feedback.infos if line.startswith("open boundary 'sea': tide on "))
    assert re.search(r"on \d+ boundary nodes, [\d,]+ m \(the line drawn: [\d,]+ m\), from node \d+ at \(", sea), sea
    assert any(line.startswith("open boundary 'river': inflow on ") for line in feedback.infos)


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


def test_without_a_mesher_a_quality_run_is_refused_with_the_install_command(automesh_provider, monkeypatch):
    from qgis.core import QgsApplication

    from automesh.core import engine
    from automesh.core.engine import pythoncdt_version
    from automesh.core.remesh import gmsh_mesher

    monkeypatch.setenv("AUTOMESH_PYTHON", "/bin/false")
    gmsh_mesher.gmsh_version.cache_clear()
    try:
        algorithm = QgsApplication.processingRegistry().algorithmById("automesh:generatemesh")
        context = QgsProcessingContext()
        ok, message = algorithm.checkParameterValues({"INPUT": sample_layer(), "NODES": 1, "MESHER": 1,
                                                      "OUTPUT_MESH": "memory:"}, context)
        assert not ok and "pip install gmsh" in message
        ok, message = algorithm.checkParameterValues({"INPUT": sample_layer(), "NODES": 1,
                                                      "OUTPUT_MESH": "memory:"}, context)
        assert ok == bool(pythoncdt_version()), "MESHER automatic runs the lattice engine without Gmsh"
        monkeypatch.setattr(engine, "pythoncdt_version", lambda: None)
        ok, message = algorithm.checkParameterValues({"INPUT": sample_layer(), "NODES": 1,
                                                      "OUTPUT_MESH": "memory:"}, context)
        assert not ok and "Gmsh or PythonCDT" in message and "pip install gmsh" in message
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

