"""qgis_process in a subprocess: list, help, runs of the algorithm and the model, exit codes."""

import json

import numpy as np
import pytest

from ..conftest import ROOT, run_qgis_process

pytestmark = pytest.mark.slow
SAMPLE_URI = f"delimitedtext://file://{ROOT}/samples/harbour.csv?type=csv&delimiter=,&xField=lon&yField=lat&crs=EPSG:4326"
ALGORITHMS = ["generatemesh", "rastermesh", "detectboundary", "meshwithinboundary", "exportadh", "importadh"]


def test_list_shows_the_provider_and_algorithms():
    result = run_qgis_process("--json", "list")
    assert result.returncode == 0, result.stderr
    providers = json.loads(result.stdout)["providers"]
    assert "automesh" in providers
    ids = set(providers["automesh"]["algorithms"])
    assert {f"automesh:{name}" for name in ALGORITHMS} <= ids
    assert "automesh:AutoMesh step by step" in ids


@pytest.mark.parametrize("name", ALGORITHMS)
def test_help_shows_parameters(name):
    result = run_qgis_process("--json", "help", f"automesh:{name}")
    assert result.returncode == 0, result.stderr
    answer = json.loads(result.stdout)
    assert answer["algorithm_details"]["short_description"]
    assert "INPUT" in answer["parameters"]
    text = run_qgis_process("help", f"automesh:{name}").stdout
    assert "CHETN-VI-47" in text and "INPUT" in text


def run_json(*args):
    result = run_qgis_process("--json", "run", *args)
    assert result.returncode == 0, result.stdout + result.stderr
    return json.loads(result.stdout)


def mesh_rows(path):
    from qgis.core import QgsVectorLayer

    layer = QgsVectorLayer(str(path), "mesh", "ogr")
    assert layer.isValid(), path
    return sorted((int(f["element_id"]), int(f["n1"]), int(f["n2"]), int(f["n3"])) for f in layer.getFeatures()), layer


def test_generatemesh_on_the_sample_writes_valid_outputs(tmp_path):
    # What `make demo` runs.
    answer = run_json("automesh:generatemesh", "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth",
                      f"OPEN_BOUNDARIES={ROOT / 'samples' / 'harbour_open_boundaries.geojson'}", "DURATION=1",
                      f"OUTPUT_BOUNDARY={tmp_path / 'b.gpkg'}", f"OUTPUT_MESH={tmp_path / 'm.gpkg'}",
                      f"OUTPUT_DROPPED={tmp_path / 'd.gpkg'}", f"OUTPUT_ADH={tmp_path / 'harbour.2dm'}")
    results = answer["results"]
    assert results["OUTPUT_CRS"] == "EPSG:32618"
    assert results["NODE_COUNT"] + results["DROPPED_COUNT"] == 3768
    rows, layer = mesh_rows(tmp_path / "m.gpkg")
    assert len(rows) == results["ELEMENT_COUNT"]
    assert layer.crs().authid() == "EPSG:32618"
    from qgis.core import QgsMeshLayer

    mesh = QgsMeshLayer(str(tmp_path / "harbour.2dm"), "harbour", "mdal")
    assert mesh.isValid()
    assert mesh.dataProvider().faceCount() == results["ELEMENT_COUNT"]
    assert mesh.dataProvider().vertexCount() == results["NODE_COUNT"]
    for suffix in (".hot", ".bc", ".prj"):
        assert (tmp_path / f"harbour{suffix}").exists()
    from automesh.core import adh

    from ..adh_rules import check_bc

    written = adh.read(tmp_path / "harbour.2dm")
    found = check_bc((tmp_path / "harbour.bc").read_text(), written.materials, written.triangles)
    assert sorted(c for cards in found["opened"].values() for c in cards) == ["NB OVH", "NB VEL"], "sea tide, river"


def test_qgis_process_runs_the_engine_and_exits_cleanly(tmp_path):
    from automesh.core.engine import pythoncdt_version

    result = run_qgis_process("run", "automesh:generatemesh", "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth",
                              f"OUTPUT_MESH={tmp_path / 'm.gpkg'}", f"OUTPUT_ADH={tmp_path / 'h.2dm'}")
    assert result.returncode == 0, result.stdout + result.stderr  # a GEOS/PROJ clash would crash at exit
    expected = "triangulation (PythonCDT" if pythoncdt_version() else "triangulation (scipy Qhull"
    assert expected in result.stdout


def test_the_model_gives_the_same_mesh_as_generatemesh(tmp_path):
    model = ROOT / "models" / "automesh_step_by_step.model3"
    run_json(str(model), "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth",
             f"mesh:OUTPUT_BOUNDARY={tmp_path / 'sb.gpkg'}",
             f"mesh:OUTPUT_MESH={tmp_path / 'sm.gpkg'}",
             f"mesh:OUTPUT_DROPPED={tmp_path / 'sd.gpkg'}",
             f"adh:OUTPUT_ADH={tmp_path / 'step.2dm'}")
    run_json("automesh:generatemesh", "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth",
             f"OUTPUT_BOUNDARY={tmp_path / 'b.gpkg'}", f"OUTPUT_MESH={tmp_path / 'm.gpkg'}",
             f"OUTPUT_DROPPED={tmp_path / 'd.gpkg'}", f"OUTPUT_ADH={tmp_path / 'whole.2dm'}")
    assert mesh_rows(tmp_path / "sm.gpkg")[0] == mesh_rows(tmp_path / "m.gpkg")[0]
    step = (tmp_path / "step.2dm").read_text().replace('"step"', '"x"')
    whole = (tmp_path / "whole.2dm").read_text().replace('"whole"', '"x"')
    assert step == whole


def test_the_model_takes_generatemesh_parameters_and_names_its_outputs_without_spaces(tmp_path):
    import re

    text = run_qgis_process("help", str(ROOT / "models" / "automesh_step_by_step.model3")).stdout
    model = set(re.findall(r"^(\S+): ", text, re.M))
    whole = json.loads(run_qgis_process("--json", "help", "automesh:generatemesh").stdout)["parameters"]
    inputs = {name for name, p in whole.items() if not name.startswith("OUTPUT")}
    model_area = {"EXTENT", "REACH"}  # generatemesh's model area: the model meshes the boundary its first step detects
    assert inputs - model_area <= set(model), f"missing from the model: {sorted(inputs - model_area - set(model))}"
    assert not model_area & set(model)
    outputs = {name for name in model if ":" in name}
    assert outputs == {"mesh:OUTPUT_BOUNDARY", "mesh:OUTPUT_MESH", "mesh:OUTPUT_DROPPED", "mesh:OUTPUT_NODES",
                       "adh:OUTPUT_ADH"}
    assert not [name for name in model if " " in name], "names a shell takes without quotes"
    # The boundary step's output is an intermediate: the model runs with the mesh and the AdH file alone.
    run_json(str(ROOT / "models" / "automesh_step_by_step.model3"), "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth",
             f"mesh:OUTPUT_MESH={tmp_path / 'm.gpkg'}", f"adh:OUTPUT_ADH={tmp_path / 'run.2dm'}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.gpkg", "run.2dm", "run.bc", "run.hot", "run.prj"]


def test_the_model_takes_open_boundaries_into_a_bc_that_passes_the_rules(tmp_path):
    from automesh.core import adh

    from ..adh_rules import check_bc

    run_json(str(ROOT / "models" / "automesh_step_by_step.model3"), "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth",
             f"OPEN_BOUNDARIES={ROOT / 'samples' / 'harbour_open_boundaries.geojson'}", "DURATION=2",
             f"mesh:OUTPUT_BOUNDARY={tmp_path / 'b.gpkg'}", f"mesh:OUTPUT_MESH={tmp_path / 'm.gpkg'}",
             f"mesh:OUTPUT_DROPPED={tmp_path / 'd.gpkg'}", f"adh:OUTPUT_ADH={tmp_path / 'run.2dm'}")
    mesh = adh.read(tmp_path / "run.2dm")
    found = check_bc((tmp_path / "run.bc").read_text(), mesh.materials, mesh.triangles)
    assert sorted(c for cards in found["opened"].values() for c in cards) == ["NB OVH", "NB VEL"]


@pytest.mark.parametrize("rows, extra, words", [
    ("x,y,z\n0,0,1\n10,10,2\n", [], "at least three"),
    ("x,y,z\n0,0,1\n10,10,2\n20,20,3\n", [], "one straight line"),
    ("x,y,z\n", [], "no points"),
    ("x,y,z\n0,0,\n10,0,\n0,10,\n", [], "not numeric"),
    ("x,y,z\n0,0,1\n10,0,2\n0,10,3\n", ["TARGET_CRS=EPSG:4326"], "is in degrees"),
    ("x,y,z\n0,0,1\n10,0,2\n0,10,3\n", ["Z_FIELD=nope"], "not in the input layer"),
])
def test_bad_input_exits_non_zero_without_a_traceback(tmp_path, rows, extra, words):
    csv = tmp_path / "pts.csv"
    csv.write_text(rows)
    uri = f"delimitedtext://file://{csv}?type=csv&delimiter=,&xField=x&yField=y&crs=EPSG:32618"
    target = tmp_path / "out.2dm"
    z_field = [a for a in extra if a.startswith("Z_FIELD=")] or ["Z_FIELD=z"]
    extra = [a for a in extra if not a.startswith("Z_FIELD=")]
    result = run_qgis_process("run", "automesh:generatemesh", "--", f"INPUT={uri}", *z_field, *extra,
                              f"OUTPUT_MESH={tmp_path / 'm.gpkg'}", f"OUTPUT_ADH={target}")
    output = result.stdout + result.stderr
    assert result.returncode != 0
    assert words in output
    assert "Traceback" not in output
    assert not target.exists() and not (tmp_path / "m.gpkg").exists()


@pytest.mark.parametrize("crs, extra, words", [
    ("", ["TARGET_CRS=EPSG:32615"], "has no CRS"),
    ("", [], "has no CRS"),
    ("&crs=EPSG:32615", [], "they look like longitudes and latitudes"),
    ("&crs=EPSG:32615", ["TARGET_CRS=EPSG:32615"], "they look like longitudes and latitudes"),
])
def test_a_csv_without_its_crs_or_with_degrees_labelled_metres_exits_cleanly(tmp_path, crs, extra, words):
    # Before: a pyproj CRSError traceback, and a mesh of degrees taken as metres.
    csv = tmp_path / "lonlat.csv"
    csv.write_text("x,y,z\n" + "".join(f"{-94 + 0.01 * (i % 7)},{29 + 0.013 * (i // 7)},{1 + i % 5}\n" for i in range(40)))
    uri = f"delimitedtext://file://{csv}?type=csv&delimiter=,&xField=x&yField=y{crs}"
    result = run_qgis_process("run", "automesh:generatemesh", "--", f"INPUT={uri}", "Z_FIELD=z", *extra,
                              f"OUTPUT_MESH={tmp_path / 'm.gpkg'}", f"OUTPUT_ADH={tmp_path / 'm.2dm'}")
    output = result.stdout + result.stderr
    assert result.returncode != 0 and words in output and "Traceback" not in output, output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lonlat.csv"], "nothing written"


@pytest.mark.parametrize("epsg, extra, words", [
    (None, ["TARGET_CRS=EPSG:32615"], "the raster has no CRS"),
    (32615, [], "they look like longitudes and latitudes"),
])
def test_a_raster_without_its_crs_or_with_degrees_labelled_metres_exits_cleanly(tmp_path, epsg, extra, words):
    # A netCDF-like DEM in lon/lat: before, TARGET_CRS made a mesh of degrees taken as metres.
    from osgeo import gdal, osr

    tiff = tmp_path / "dem.tif"
    dataset = gdal.GetDriverByName("GTiff").Create(str(tiff), 50, 40, 1, gdal.GDT_Float32)
    dataset.SetGeoTransform((-94.0, 1e-3, 0.0, 29.0, 0.0, -1e-3))
    if epsg:
        srs = osr.SpatialReference()
        srs.ImportFromEPSG(epsg)
        dataset.SetProjection(srs.ExportToWkt())
    dataset.GetRasterBand(1).WriteArray(np.full((40, 50), -5.0, dtype=np.float32))
    dataset = None
    result = run_qgis_process("run", "automesh:rastermesh", "--", f"INPUT={tiff}", *extra,
                              f"OUTPUT_MESH={tmp_path / 'm.gpkg'}", f"OUTPUT_ADH={tmp_path / 'm.2dm'}")
    output = result.stdout + result.stderr
    assert result.returncode != 0 and words in output and "Traceback" not in output, output
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith("m.")], "nothing written"


def test_unwritable_output_path_is_a_clear_error(tmp_path):
    result = run_qgis_process("run", "automesh:generatemesh", "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth",
                              f"OUTPUT_MESH={tmp_path / 'm.gpkg'}", "OUTPUT_ADH=/proc/automesh/none.2dm")
    output = result.stdout + result.stderr
    assert result.returncode != 0
    assert "cannot write" in output or "does not exist" in output
    assert "Traceback" not in output


def test_sample_mesh_nodes_match_the_csv(tmp_path):
    run_json("automesh:generatemesh", "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth",
             f"OUTPUT_MESH={tmp_path / 'm.gpkg'}", f"OUTPUT_ADH={tmp_path / 'h.2dm'}")
    from automesh.core import adh

    written = adh.read(tmp_path / "h.2dm")
    depth = np.loadtxt(ROOT / "samples" / "harbour.csv", delimiter=",", skiprows=1, usecols=3)
    np.testing.assert_allclose(np.sort(-written.nodes[:, 2]), np.sort(depth))


def test_a_polygon_layer_exits_non_zero(tmp_path):
    csv = tmp_path / "poly.csv"
    csv.write_text('wkt\n"POLYGON ((0 0, 10 0, 10 10, 0 0))"\n')
    uri = f"delimitedtext://file://{csv}?type=csv&delimiter=,&wktField=wkt&crs=EPSG:32618"
    result = run_qgis_process("run", "automesh:generatemesh", "--", f"INPUT={uri}", f"OUTPUT_MESH={tmp_path / 'm.gpkg'}")
    output = result.stdout + result.stderr
    assert result.returncode != 0 and "Traceback" not in output
    assert "not a point layer" in output or "not match" in output.lower() or "invalid" in output.lower()


def test_a_quality_mesh_through_qgis_process_and_the_model(tmp_path):
    from automesh.core.remesh import gmsh_version

    if gmsh_version()[0] is None:
        pytest.skip(f"Gmsh cannot run here ({gmsh_version()[1]})")
    answer = run_json("automesh:generatemesh", "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth", "NODES=1",
                      "ELEMENT_SIZE=80", f"OUTPUT_MESH={tmp_path / 'q.gpkg'}", f"OUTPUT_ADH={tmp_path / 'q.2dm'}")
    results = answer["results"]
    rows, _ = mesh_rows(tmp_path / "q.gpkg")
    assert len(rows) == results["ELEMENT_COUNT"] > 0
    model = ROOT / "models" / "automesh_step_by_step.model3"
    run_json(str(model), "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth", "NODES=1", "ELEMENT_SIZE=80",
             f"mesh:OUTPUT_BOUNDARY={tmp_path / 'sb.gpkg'}", f"mesh:OUTPUT_MESH={tmp_path / 'sm.gpkg'}",
             f"mesh:OUTPUT_DROPPED={tmp_path / 'sd.gpkg'}",
             f"adh:OUTPUT_ADH={tmp_path / 'step.2dm'}")
    step_rows, _ = mesh_rows(tmp_path / "sm.gpkg")
    assert abs(len(step_rows) - len(rows)) <= 0.02 * len(rows), "the model's quality mesh is the same size"


def test_a_raster_through_qgis_process(tmp_path):
    from ..algorithms.test_user_data import bay, write_tiff

    tiff = write_tiff(tmp_path / "bay.tif", bay())
    answer = run_json("automesh:rastermesh", "--", f"INPUT={tiff}", "DEPTH_CONVENTION=0", f"OUTPUT_MESH={tmp_path / 'r.gpkg'}",
                      f"OUTPUT_ADH={tmp_path / 'r.2dm'}")
    rows, _ = mesh_rows(tmp_path / "r.gpkg")
    assert len(rows) == answer["results"]["ELEMENT_COUNT"] > 0
    bad = run_qgis_process("run", "automesh:rastermesh", "--", f"INPUT={tiff}", "DEPTH_CONVENTION=0", "SHORELINE_LEVEL=900",
                           f"OUTPUT_MESH={tmp_path / 'bad.gpkg'}")
    assert bad.returncode != 0 and "SHORELINE_LEVEL 900" in bad.stdout + bad.stderr
    assert "Traceback" not in bad.stdout + bad.stderr


def test_land_and_breaklines_through_qgis_process_and_the_model(tmp_path):
    from automesh.core.engine import pythoncdt_version

    if pythoncdt_version() is None:
        pytest.skip("PythonCDT is not installed (tools/setup.sh does)")
    lonlat = np.loadtxt(ROOT / "samples" / "harbour.csv", delimiter=",", skiprows=1, usecols=(1, 2))
    (west, south), (east, north) = lonlat.min(axis=0), lonlat.max(axis=0)
    middle = 0.5 * (west + east), 0.5 * (south + north)
    size = 0.08 * (east - west), 0.08 * (north - south)
    land = tmp_path / "land.geojson"
    land.write_text(json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {},
        "geometry": {"type": "Polygon", "coordinates": [[
            [middle[0] - size[0], middle[1] - size[1]], [middle[0] + size[0], middle[1] - size[1]],
            [middle[0] + size[0], middle[1] + size[1]], [middle[0] - size[0], middle[1] + size[1]],
            [middle[0] - size[0], middle[1] - size[1]]]]}}]}))
    lines = tmp_path / "lines.geojson"
    lines.write_text(json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {},
        "geometry": {"type": "LineString", "coordinates": [[west + 0.2 * (east - west), south + 0.3 * (north - south)],
                                                           [east - 0.2 * (east - west), south + 0.35 * (north - south)]]}}]}))
    answer = run_json("automesh:generatemesh", "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth", f"LAND={land}",
                      f"BREAKLINES={lines}", f"OUTPUT_MESH={tmp_path / 'm.gpkg'}", f"OUTPUT_DROPPED={tmp_path / 'd.gpkg'}")
    plain = run_json("automesh:generatemesh", "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth",
                     f"OUTPUT_MESH={tmp_path / 'p.gpkg'}")
    assert answer["results"]["DROPPED_COUNT"] > plain["results"]["DROPPED_COUNT"]  # the soundings on land
    model = ROOT / "models" / "automesh_step_by_step.model3"
    step = run_json(str(model), "--", f"INPUT={SAMPLE_URI}", "Z_FIELD=depth", f"LAND={land}", f"BREAKLINES={lines}",
                    f"mesh:OUTPUT_BOUNDARY={tmp_path / 'sb.gpkg'}", f"mesh:OUTPUT_MESH={tmp_path / 'sm.gpkg'}",
                    f"mesh:OUTPUT_DROPPED={tmp_path / 'sd.gpkg'}",
                    f"adh:OUTPUT_ADH={tmp_path / 'step.2dm'}")
    step_rows, _ = mesh_rows(tmp_path / "sm.gpkg")
    rows, _ = mesh_rows(tmp_path / "m.gpkg")
    assert abs(len(step_rows) - len(rows)) <= 0.02 * len(rows), step
