"""Real meshes from ../shared/data/real (skipped with the reason when that folder is absent)."""

import numpy as np
import pytest
import realdata

from automesh.core import adh, generate_mesh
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
    materials = np.ones(triangles.shape[0], dtype=np.int64)
    paths = adh.export_adh(tmp_path / "shinnecock.2dm", xyz, triangles, materials, crs="EPSG:32618",
                           depth_positive_down=True, water_surface=0.0)
    back = adh.read_mesh(paths["mesh"])
    assert back.nodes.shape == (3070, 3) and back.triangles.shape == (5780, 3)
    np.testing.assert_array_equal(back.nodes[:, :2], xyz[:, :2])
    np.testing.assert_array_equal(back.nodes[:, 2], -xyz[:, 2])
    np.testing.assert_array_equal(back.triangles, triangles)
    assert len(back.node_strings) == 1, "one boundary loop, no islands"
    hot = paths["hot"].read_text().split()
    depths = np.array(hot[hot.index("0", hot.index("TS")) + 2:-1], dtype=float)
    assert depths.size == 3070 and (depths >= 0).all()
    assert (depths == 0).sum() == int((xyz[:, 2] <= 0).sum()), "dry nodes start dry"


def test_automesh_of_the_shinnecock_nodes_exports_for_adh(tmp_path):
    xyz, _ = shinnecock()
    mesh = generate_mesh(xyz)
    used, ids = mesh.mesh_nodes, mesh.node_ids
    assert used.size + mesh.dropped.size == 3070
    paths = adh.export_adh(tmp_path / "auto.2dm", mesh.nodes[used], ids[mesh.triangles] - 1, mesh.materials,
                           crs="EPSG:32618")
    back = adh.read_mesh(paths["mesh"])
    assert back.triangles.shape[0] == mesh.triangles.shape[0]
    assert len(back.node_strings) == len(boundary_rings(mesh.nodes[used, :2], ids[mesh.triangles] - 1))


# Measured (bench/bench_fidelity.py): Shinnecock 0.9974 / 0.0026, Mississippi 0.9920 / 0.0078,
# Albemarle-Pamlico 0.9909 / 0.0092 (iou / web); the paper's method: 0.9966, 0.9838, 0.8717 iou.
@pytest.mark.parametrize("name, floor, most_web", [("shinnecock", 0.995, 0.004), ("mississippi", 0.988, 0.011),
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
    domain = shapely.union_all(shapely.polygons(xy[mesh.triangles]))
    iou = shapely.intersection(domain, truth).area / shapely.union(domain, truth).area
    web = shapely.difference(domain, truth).area / truth.area
    assert iou >= floor and web <= most_web
    assert mesh.dropped.size == 0
    degree = np.bincount(boundary_edges(mesh.triangles).ravel(), minlength=xy.shape[0])
    assert (degree <= 2).all(), "no bow-tie node"
