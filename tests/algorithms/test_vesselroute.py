"""automesh:vesselroute through processing.run: on the demo harbour's AdH file and mesh layer."""

import numpy as np
import pytest
from qgis.core import QgsMeshDatasetIndex, QgsMeshLayer, QgsProcessingException

from automesh.core import adh
from automesh.core.route import vessel_route

from ..conftest import ROOT
from .helpers import LogRecorder, layer_of, sample_layer
from .helpers import generate as run

SEA_LONLAT = "-75.8,36.8865 [EPSG:4326]"      # 1.5 km offshore of the inlet
BASIN_LONLAT = "-75.8112,36.9090 [EPSG:4326]"  # in the harbour basin


@pytest.fixture(scope="module")
def harbour_2dm(tmp_path_factory, automesh_plugin):
    target = tmp_path_factory.mktemp("route") / "harbour.2dm"
    run({"INPUT": sample_layer(), "Z_FIELD": "depth", "OUTPUT_ADH": str(target)})
    return target


def route(parameters, feedback=None):
    import processing
    from qgis.core import QgsProcessingContext, QgsProcessingFeedback, QgsProject

    context = QgsProcessingContext()
    context.setProject(QgsProject.instance())
    result = processing.run("automesh:vesselroute", {"OUTPUT": "memory:", **parameters}, context=context,
                            feedback=feedback or QgsProcessingFeedback())
    return result, context


def test_a_route_from_the_sea_into_the_basin_on_the_adh_file(automesh_provider, harbour_2dm):
    feedback = LogRecorder()
    result, context = route({"MESH": str(harbour_2dm), "START": SEA_LONLAT, "END": BASIN_LONLAT, "DRAFT": 1.0},
                            feedback)
    layer = layer_of(result, "OUTPUT", context)
    assert layer.crs().authid() == "EPSG:32618", "in the mesh's CRS (from the .prj)"
    feature = next(layer.getFeatures())
    assert feature["length"] == pytest.approx(result["LENGTH"]) and result["MIN_DEPTH"] >= 1.5
    assert result["CONTROLLING_DEPTH"] >= result["MIN_DEPTH"] - 1e-9
    mesh = adh.read(harbour_2dm)
    line = feature.geometry().asPolyline()
    start, end = np.array([line[0].x(), line[0].y()]), np.array([line[-1].x(), line[-1].y()])
    core = vessel_route(mesh, start, end, draft=1.0)
    assert core.length == pytest.approx(result["LENGTH"], rel=1e-6)
    assert any(line.startswith("route:") for line in feedback.infos)
    from automesh.algorithms.styles import style_route_layer

    style_route_layer(layer)
    kinds = [layer.renderer().symbol().symbolLayer(k).layerType() for k in range(layer.renderer().symbol().symbolLayerCount())]
    assert kinds == ["SimpleLine", "MarkerLine", "MarkerLine"], "a line through every vertex, with arrowheads"


def test_a_draft_too_deep_says_the_controlling_depth_and_where(automesh_provider, harbour_2dm):
    with pytest.raises(QgsProcessingException, match=r"the deepest passage is \d+\.\d\d m, at \(") as error:
        route({"MESH": str(harbour_2dm), "START": SEA_LONLAT, "END": BASIN_LONLAT, "DRAFT": 6.0,
               "SNAP_TOLERANCE": 100})
    assert "reduce DRAFT" in str(error.value)


def test_a_start_on_land_is_an_error_unless_snapped(automesh_provider, harbour_2dm):
    land = "-75.812,36.9014 [EPSG:4326]"  # on the barrier west of the inlet
    with pytest.raises(QgsProcessingException, match="set SNAP_TOLERANCE to at least"):
        route({"MESH": str(harbour_2dm), "START": land, "END": BASIN_LONLAT, "DRAFT": 0.5})
    feedback = LogRecorder()
    route({"MESH": str(harbour_2dm), "START": land, "END": BASIN_LONLAT, "DRAFT": 0.5, "SNAP_TOLERANCE": 500},
          feedback)
    assert any("the start point was moved" in line for line in feedback.infos)


def test_a_depth_dataset_of_the_mesh_layer(automesh_provider, harbour_2dm, tmp_path):
    # A results file in the 2DM dataset format MDAL reads: a depth of 20 m everywhere.
    mesh = adh.read(harbour_2dm)
    dataset = tmp_path / "depth.dat"
    dataset.write_text("DATASET\nOBJTYPE \"mesh2d\"\nBEGSCL\n"
                       f"ND {mesh.nodes.shape[0]}\nNC {mesh.triangles.shape[0]}\nNAME \"water depth\"\nTS 0 0\n"
                       + "20.0\n" * mesh.nodes.shape[0] + "ENDDS\n")
    layer = QgsMeshLayer(str(harbour_2dm), "harbour", "mdal")
    assert layer.dataProvider().addDataset(str(dataset))
    group = next(g for g in range(layer.datasetGroupCount())
                 if layer.datasetGroupMetadata(QgsMeshDatasetIndex(g)).name() == "water depth")
    result, _ = route({"MESH": layer, "START": SEA_LONLAT, "END": BASIN_LONLAT, "DRAFT": 15.0, "DEPTH": [group]})
    assert result["CONTROLLING_DEPTH"] == pytest.approx(20.0)


def test_the_help_names_every_parameter(automesh_provider):
    alg = automesh_provider.algorithm("vesselroute")
    for parameter in alg.parameterDefinitions():
        assert parameter.name() in alg.shortHelpString(), parameter.name()
    assert ROOT.exists()
