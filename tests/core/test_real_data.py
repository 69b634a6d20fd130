"""Real meshes from ../shared/data/real (skipped with the reason when that folder is absent)."""

import numpy as np
import pytest
import realdata

from automesh.core import Mesh, adh, generate_mesh
from automesh.core.topology import boundary_edges, boundary_rings


def shinnecock():
    case = realdata.read_case("shinnecock")
    if case is None:
        pytest.skip(realdata.missing_reason(*realdata.CASES["shinnecock"]))
    nodes, triangles = case
    xy = realdata.project(nodes[:, :2], "EPSG:32618")
    return np.column_stack([xy, nodes[:, 2]]), triangles


def test_the_human_shinnecock_mesh_round_trips_through_the_adh_writer(tmp_path):
    xyz, triangles = shinnecock()
    mesh = Mesh(nodes=xyz, triangles=triangles, materials=np.ones(triangles.shape[0], dtype=np.int64),
                rings=tuple(boundary_rings(xyz[:, :2], triangles)), crs="EPSG:32618")
    paths = adh.write(tmp_path / "shinnecock.2dm", mesh, water_surface=0.0)
    back = adh.read(paths["mesh"])
    assert back.nodes.shape == (3070, 3) and back.triangles.shape == (5780, 3)
    np.testing.assert_array_equal(back.nodes[:, :2], xyz[:, :2])
    np.testing.assert_array_equal(back.nodes[:, 2], -xyz[:, 2])
    np.testing.assert_array_equal(back.triangles, triangles)
    assert len(back.rings) == 1, "one boundary loop, no islands"
    hot = paths["hot"].read_text().split()
    depths = np.array(hot[hot.index("0", hot.index("TS")) + 2:-1], dtype=float)
    assert depths.size == 3070
    np.testing.assert_allclose(depths, xyz[:, 2], err_msg="water surface 0 minus the bed: the depth itself")
    assert (depths < 0).sum() == int((xyz[:, 2] < 0).sum()) > 0, "dry nodes get a negative depth, not 0"


def test_automesh_of_the_shinnecock_nodes_exports_for_adh(tmp_path):
    xyz, _ = shinnecock()
    mesh = generate_mesh(xyz, crs="EPSG:32618")
    assert mesh.nodes.shape[0] + mesh.dropped_rows.size == 3070
    paths = adh.write(tmp_path / "auto.2dm", mesh)
    back = adh.read(paths["mesh"])
    assert back.triangles.shape[0] == mesh.triangles.shape[0]
    _, _, _, strings, _ = adh.parse_2dm(paths["mesh"])
    assert len(strings) == len(mesh.rings) == len(boundary_rings(mesh.nodes[:, :2], mesh.triangles))


# Measured (bench/bench_fidelity.py): Shinnecock 0.9974 / 0.0026, Mississippi 0.9987 / 0.0009,
# Albemarle-Pamlico 0.9910 / 0.0091 (iou / web); the paper's method: 0.9966, 0.9838, 0.8717 iou.
# The Mississippi's web was 0.0078 before the levee chains, 0.0017 before their second look and
# 0.0013 before the repair stopped keeping long levee strips again at their bends.
@pytest.mark.parametrize("name, floor, most_web", [("shinnecock", 0.995, 0.004), ("mississippi", 0.998, 0.0011),
                                                   ("apes", 0.988, 0.011)])
def test_the_adaptive_boundary_fits_the_human_meshes(name, floor, most_web):
    import shapely

    case = realdata.read_case(name)
    if case is None:
        pytest.skip(realdata.missing_reason(*realdata.CASES[name]))
    nodes, triangles = case
    xy = realdata.project(nodes[:, :2], realdata.UTM_OF[name])
    truth = shapely.coverage_union_all(shapely.polygons(xy[triangles]))
    mesh = generate_mesh(np.column_stack([xy, nodes[:, 2]]))
    domain = shapely.union_all(shapely.polygons(mesh.nodes[mesh.triangles, :2]))
    iou = shapely.intersection(domain, truth).area / shapely.union(domain, truth).area
    web = shapely.difference(domain, truth).area / truth.area
    assert iou >= floor and web <= most_web
    assert mesh.dropped_rows.size == 0
    degree = np.bincount(boundary_edges(mesh.triangles).ravel(), minlength=mesh.nodes.shape[0])
    assert (degree <= 2).all(), "no bow-tie node"


@pytest.mark.parametrize("mode", ["data", "depth"])
def test_the_quality_mesh_of_shinnecock_is_graded_and_fits_its_boundary(mode):
    from automesh.core.remesh import QualityOptions, gmsh_version, quality_mesh
    from automesh.core.remesh import report as rp

    if gmsh_version()[0] is None:
        pytest.skip(f"Gmsh cannot run here ({gmsh_version()[1]}); tools/setup.sh installs it")
    xyz, _ = shinnecock()
    soundings_mesh = generate_mesh(xyz, crs="EPSG:32618")
    mesh = quality_mesh(soundings_mesh, options=QualityOptions(size_mode=mode))
    assert rp.size_report(mesh, 0.25)["graded_pairs"] >= 0.99
    assert rp.fit_report(mesh, soundings_mesh.boundary)["fit_max_elements"] <= 0.5
    assert rp.shape_report(mesh)["share_25"] >= 0.99


@pytest.mark.parametrize("label, most_dropped", [(realdata.COOS_SURVEY, 18 + 10), (realdata.COOS_GRID, 0)])
def test_the_coos_bay_meshes_put_no_element_over_land(label, most_dropped):
    """Single-beam lines up separate channels used to be joined across the land by wedges (1.1 km²
    beyond the model grid of the same estuary, in one triangle of 1.2 km² and fans of slivers);
    a creek of the model grid two rows of nodes wide must not pass for a survey track (0.36 km²
    of wedges when its nodes lent their spacing across the land)."""
    over_land = realdata.coos_bay_land_judge(realdata.COOS_CRS[label])
    xyz = dict(realdata.coos_bay_sets()).get(label)
    if over_land is None or xyz is None:
        pytest.skip(realdata.missing_reason("coos_bay"))
    mesh = generate_mesh(xyz)
    assert over_land(mesh.nodes[:, :2], mesh.triangles) < 0.01e6
    assert mesh.dropped_rows.size <= most_dropped  # the survey's 18 repeated soundings, a few isolated ends
    degree = np.bincount(boundary_edges(mesh.triangles).ravel(), minlength=mesh.nodes.shape[0])
    assert (degree <= 2).all(), "no bow-tie node"
