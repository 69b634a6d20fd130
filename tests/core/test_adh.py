"""AdH files: round trips, an independent reader, every rule AdH enforces, golden files."""

from pathlib import Path

import numpy as np
import pytest

from automesh.core import Mesh, adh, generate_mesh
from automesh.core.topology import boundary_rings

GOLDEN = Path(__file__).resolve().parent.parent / "data" / "golden"


def tiny_mesh(nodes=None, triangles=None, materials=None, crs=None) -> Mesh:
    nodes = np.array([[500000.0, 4000000.0, 2.0], [500010.0, 4000000.0, 3.5], [500010.0, 4000010.0, 1.0],
                      [500000.0, 4000010.0, -0.5]]) if nodes is None else nodes
    triangles = np.array([[0, 1, 2], [0, 2, 3]]) if triangles is None else triangles
    materials = np.array([1, 2]) if materials is None else materials
    return Mesh(nodes=nodes, triangles=triangles, materials=materials, rings=(), crs=crs)


def harbour(sample_xyz) -> Mesh:
    return generate_mesh(sample_xyz + [500000.0, 4000000.0, 0.0], crs="EPSG:32618")


def test_round_trip_keeps_nodes_elements_materials_rings_and_crs(tmp_path, sample_xyz):
    mesh = harbour(sample_xyz)
    nodes_before, triangles_before = mesh.nodes.copy(), mesh.triangles.copy()
    paths = adh.write(tmp_path / "harbour.2dm", mesh)
    np.testing.assert_array_equal(mesh.nodes, nodes_before, "the writer leaves the mesh as it is")
    np.testing.assert_array_equal(mesh.triangles, triangles_before)
    back = adh.read(paths["mesh"])
    np.testing.assert_array_equal(back.nodes[:, :2], mesh.nodes[:, :2])
    np.testing.assert_array_equal(back.nodes[:, 2], -mesh.nodes[:, 2])
    np.testing.assert_array_equal(back.bed_elevation, mesh.bed_elevation)
    np.testing.assert_array_equal(back.triangles, mesh.triangles)
    np.testing.assert_array_equal(back.materials, mesh.materials)
    assert [r.tolist() for r in back.rings] == [r.tolist() for r in mesh.rings]
    assert back.crs == "EPSG:32618", "the CRS comes back from the .prj"
    _, _, _, strings, name = adh.parse_2dm(paths["mesh"])
    assert [s.tolist() for s, _ in strings] == [np.r_[r, r[:1]].tolist() for r in mesh.rings]
    assert name == "harbour"
    assert {p.suffix for p in paths.values()} == {".2dm", ".hot", ".bc", ".prj"}


def test_an_independent_reader_agrees(tmp_path, sample_xyz):
    py2dm = pytest.importorskip("py2dm")
    mesh = harbour(sample_xyz)
    paths = adh.write(tmp_path / "h.3dm", mesh)
    with py2dm.Reader(str(paths["mesh"])) as reader:
        assert reader.num_nodes == mesh.nodes.shape[0]
        assert reader.num_elements == mesh.triangles.shape[0]
        assert reader.materials_per_element == 1
        first = reader.element(1)
        assert tuple(first.nodes) == tuple(int(i) + 1 for i in mesh.triangles[0])
        node = reader.node(1)
        assert (node.x, node.y) == tuple(mesh.nodes[0, :2])
        strings = list(reader.iter_node_strings())
        assert len(strings) == reader.num_node_strings == len(mesh.rings) >= 1


def test_coordinates_keep_millimetres(tmp_path):
    mesh = tiny_mesh()
    mesh.nodes[:, :2] += 0.0004
    adh.write(tmp_path / "m.2dm", mesh)
    back = adh.read(tmp_path / "m.2dm")
    np.testing.assert_array_equal(back.nodes[:, :2], mesh.nodes[:, :2])
    np.testing.assert_array_equal(back.bed_elevation, mesh.bed_elevation)


@pytest.mark.parametrize("change, words", [
    (lambda n, t, m: (n, t[:, [0, 2, 1]], m), "run clockwise"),
    (lambda n, t, m: (np.vstack([n, [500005.0, 4000000.0 + 1e-8, 1.0]]), np.array([[0, 1, 2], [0, 1, 4], [0, 2, 3]]),
                      np.array([1, 1, 1])), "under 1e-06"),
    (lambda n, t, m: (n, t, np.array([1, 0])), "material below 1"),
    (lambda n, t, m: (n, np.array([[0, 1, 2], [0, 2, 7]]), m), "does not exist"),
    (lambda n, t, m: (n[:, :2], t, m), "(N, 3)"),
    (lambda n, t, m: (n * [1, 1, np.nan], t, m), "not finite"),
    (lambda n, t, m: (np.vstack([n, [500020.0, 4000020.0, 1.0]]), t, m), "in no element"),
])
def test_each_rule_rejects_a_violating_mesh(tmp_path, change, words):
    start = tiny_mesh()
    nodes, triangles, materials = change(start.nodes, start.triangles, start.materials)
    target = tmp_path / "bad.2dm"
    with pytest.raises(ValueError, match=words.replace("(", r"\(").replace(")", r"\)")):
        adh.write(target, tiny_mesh(nodes, triangles, materials))
    assert list(tmp_path.iterdir()) == [], "no file, not even a temporary one, is left"


def test_degrees_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="in degrees"):
        adh.write(tmp_path / "m.2dm", tiny_mesh(crs="EPSG:4326"))
    assert list(tmp_path.iterdir()) == []


def test_unwritable_folder_says_so(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        adh.write(tmp_path / "missing" / "m.2dm", tiny_mesh())


def test_a_failed_write_leaves_no_half_file(tmp_path, monkeypatch):
    target = tmp_path / "m.2dm"

    def exploding_lines(mesh, name):
        yield "MESH2D\n"
        raise OSError("disk full")

    monkeypatch.setattr(adh, "mesh_lines", exploding_lines)
    with pytest.raises(OSError):
        adh.write(target, tiny_mesh())
    assert list(tmp_path.iterdir()) == []


def test_hotstart_depths_are_negative_where_dry(tmp_path):
    # AdH reads an exact 0 as "just dry" and takes the surface there for the bed.
    depths = adh.initial_depths(np.array([-3.0, 0.5, 2.0]), water_surface=1.0)
    np.testing.assert_array_equal(depths, [4.0, 0.5, -1.0])


def test_node_strings_are_ten_ids_a_line_with_the_last_negative():
    lines = adh._string_lines("NS", list(range(1, 24)), "boundary_1")
    assert [len(line.split()) - 1 for line in lines] == [10, 10, 4]
    assert lines[-1].split()[-2] == "-23" and lines[-1].split()[-1] == "boundary_1"


def write_tiny(folder: Path) -> dict:
    mesh = tiny_mesh(crs="EPSG:32618")
    mesh = Mesh(nodes=mesh.nodes, triangles=mesh.triangles, materials=mesh.materials,
                rings=tuple(boundary_rings(mesh.nodes[:, :2], mesh.triangles)), crs="EPSG:32618")
    return adh.write(folder / "tiny.2dm", mesh, water_surface=0.5)


@pytest.mark.parametrize("kind", ["mesh", "hot", "bc"])
def test_golden_files_for_a_tiny_mesh(tmp_path, kind):
    paths = write_tiny(tmp_path)
    expected = (GOLDEN / paths[kind].name).read_text()
    assert paths[kind].read_text() == expected


def test_read_splits_quads_and_reads_strings(tmp_path):
    text = "MESH2D\nND 1 0 0 1\nND 2 1 0 1\nND 3 1 1 1\nND 4 0 1 1\nE4Q 1 1 2 3 4 2\nNS 1 2 3 -4 edge\n"
    (tmp_path / "q.2dm").write_text(text)
    nodes, triangles, materials, strings, _ = adh.parse_2dm(tmp_path / "q.2dm")
    assert triangles.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert materials.tolist() == [2, 2]
    assert strings[0][0].tolist() == [0, 1, 2, 3] and strings[0][1] == "edge"
    mesh = adh.read(tmp_path / "q.2dm")
    assert mesh.crs is None and not mesh.z_is_depth and len(mesh.rings) == 1


@pytest.mark.parametrize("text, words", [
    ("hello\n", "not a 2DM"),
    ("MESH2D\nND 1 0 0 1\nND 3 1 0 1\nND 4 1 1 1\nE3T 1 1 3 4 1\n", "without gaps"),
    ("MESH2D\nND 1 0 0 x\n", "line 2"),
])
def test_reading_a_bad_file_names_the_problem(tmp_path, text, words):
    (tmp_path / "b.2dm").write_text(text)
    with pytest.raises(ValueError, match=words):
        adh.read(tmp_path / "b.2dm")


