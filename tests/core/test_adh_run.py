"""What AdH 4.31 needs to run the files (docs/adh-format.md, from running AdH on them): every .bc
passes the rules checker for each material setting and open-boundary kind; hotstart depths are
negative where dry; a .3dm gets its .faces; numbering for bandwidth; normal file modes."""

import os
from pathlib import Path

import numpy as np
import pytest
import shapely

from automesh.core import Mesh, adh, generate_mesh
from automesh.core.open_boundaries import (
    make_open_boundaries,
    read_series,
    snap_to_boundary,
    tide_series,
)
from automesh.core.topology import boundary_edges

from ..adh_rules import check_bc, parse

GOLDEN = Path(__file__).resolve().parent.parent / "data" / "golden"


@pytest.fixture(scope="module")
def harbour(sample_xyz):
    return generate_mesh(sample_xyz + [500000.0, 4000000.0, 0.0], crs="EPSG:32618")


def sample_lines(offset=(500000.0, 4000000.0)):
    import make_sample

    return [(kind, props, xy + offset) for kind, props, xy in make_sample.open_boundary_lines()]


def with_materials(mesh: Mesh, materials) -> Mesh:
    from dataclasses import replace

    return replace(mesh, materials=np.asarray(materials, dtype=np.int64))


@pytest.mark.parametrize("materials", ["one", "two", "gaps"])
def test_every_bc_passes_the_rules_for_each_material_setting(tmp_path, harbour, materials):
    m = harbour.triangles.shape[0]
    values = {"one": np.ones(m), "two": 1 + (np.arange(m) % 2), "gaps": np.where(np.arange(m) % 3, 2, 5)}[materials]
    mesh = with_materials(harbour, values)
    paths = adh.write(tmp_path / "h.2dm", mesh)
    found = check_bc(paths["bc"].read_text(), mesh.materials, mesh.triangles)
    top = int(values.max())
    assert found["material_strings"] == {k: k for k in range(1, top + 1)}, "MTS <material> <string>"
    assert set(found["strings"].values()) == {"material"}, "walls need no string: no EGS without a card"


def test_a_still_water_run_has_no_edge_string_at_all(tmp_path, harbour):
    text = adh.write(tmp_path / "h.2dm", harbour)["bc"].read_text()
    cards, _ = parse(text)
    assert not [c for c in cards if c[0] in ("EGS", "NB", "NDS")], "the fatal 'boundary type -3' came from these"


@pytest.mark.parametrize("kinds", [("tide",), ("inflow",), ("tide", "inflow")])
def test_open_boundaries_of_each_kind_pass_the_rules(tmp_path, harbour, kinds):
    lines = [(kind, props, xy) for kind, props, xy in sample_lines() if kind in kinds]
    boundaries = make_open_boundaries(harbour, [xy for _, _, xy in lines], [{"kind": k, **p} for k, p, _ in lines],
                                      duration_s=7200.0)
    assert [b.kind for b in boundaries] == list(kinds)
    paths = adh.write(tmp_path / "h.2dm", harbour, open_boundaries=boundaries, duration_s=7200.0, time_step=20.0)
    found = check_bc(paths["bc"].read_text(), harbour.materials, harbour.triangles)
    opened = {card for cards in found["opened"].values() for card in cards}
    assert opened == {"NB OVH" if k == "tide" else "NB VEL" for k in kinds}
    for boundary in boundaries:
        string = next(s for s, edges in found["edges"].items() if edges[0][0] == boundary.nodes[0] + 1)
        assert [a for a, _ in found["edges"][string]] + [found["edges"][string][-1][1]] == (boundary.nodes + 1).tolist()
    cards = found["cards"]
    tc = {c[1]: float(c[2]) for c in cards if c[0] == "TC"}
    assert tc["TF"] == 7200.0
    for card in cards:
        if card[:2] == ["NB", "OVH"]:
            vx, vy, eta = (found["series"][int(i)] for i in card[3:6])
            assert not vx[:, 1].any() and not vy[:, 1].any(), "zero-velocity series"
            np.testing.assert_allclose(eta[:, 1], 0.5 * np.sin(2 * np.pi * eta[:, 0] / (12.42 * 3600)), atol=1e-12,
                                       err_msg="the M2-like sine of 0.5 m")
            assert eta[-1, 0] >= 7200.0, "the series covers the run"
        if card[:2] == ["NB", "VEL"]:
            q = found["series"][int(card[3])]
            river = next(b for b in boundaries if b.kind == "inflow")
            assert q[:, 1] == pytest.approx(20.0 / river.length(harbour)), "unit discharge: 20 m3/s over the width"


def test_the_sample_lines_snap_to_the_sea_edge_and_the_river_end(harbour):
    (_, _, sea), (_, _, river) = [(k, p, xy) for k, p, xy in sample_lines()]
    sea_nodes = snap_to_boundary(harbour, sea)
    river_nodes = snap_to_boundary(harbour, river)
    xy = harbour.nodes[:, :2] - [500000.0, 4000000.0]
    assert (xy[sea_nodes, 1] < 80).all() and np.ptp(xy[sea_nodes, 0]) > 4800, "the three open sides of the sea"
    assert (xy[river_nodes, 1] > 2900).all() and 60 < np.ptp(xy[river_nodes, 0]) < 140, "across the river's end"
    directed = {tuple(e) for e in boundary_edges(harbour.triangles).tolist()}
    for nodes in (sea_nodes, river_nodes):
        assert all((a, b) in directed for a, b in zip(nodes[:-1], nodes[1:])), "boundary edges, mesh on the left"


def test_a_line_whose_middle_strays_into_the_mesh_is_refused_and_says_where(harbour):
    # The sea line's ends on the boundary, but its middle drawn 1 km into the sea.
    (_, _, sea), _ = sample_lines()
    bowed = np.vstack([sea[:2], [[500000.0, 4000000.0 - 800.0]], sea[2:]])
    with pytest.raises(ValueError, match=r"line 1 \(tide\): the line and the boundary run it snapped to \(\d+ nodes, "
                                         r"9,\d\d\d m\) are [89]\d\d m apart at \(\d+\.\d, \d+\.\d\), more than the "
                                         r"snap tolerance there"):
        make_open_boundaries(harbour, [bowed], [{"kind": "tide", "amplitude": 0.5}])
    assert make_open_boundaries(harbour, [bowed], [{"kind": "tide", "amplitude": 0.5}], tolerance=1500.0)


def test_bad_open_boundaries_say_what_to_do(harbour):
    far = np.array([[0.0, 0.0], [10.0, 0.0]])
    with pytest.raises(ValueError, match="does not start and end near the mesh boundary"):
        make_open_boundaries(harbour, [far], [{"kind": "tide", "amplitude": 1.0}])
    (_, _, sea), _ = sample_lines()
    with pytest.raises(ValueError, match="neither an amplitude nor a series"):
        make_open_boundaries(harbour, [sea], [{"kind": "tide"}])
    with pytest.raises(ValueError, match="neither a discharge nor a series"):
        make_open_boundaries(harbour, [sea], [{"kind": "inflow"}])
    with pytest.raises(ValueError, match="both cover the boundary edge"):
        make_open_boundaries(harbour, [sea, sea], [{"kind": "tide", "amplitude": 1.0}] * 2)
    assert make_open_boundaries(harbour, [sea], [{"kind": "wall"}]) == [], "a wall opens no edge"
    for kind in ("tidee", None, ""):
        with pytest.raises(ValueError, match="line 1 of OPEN_BOUNDARIES has .*; set its field 'kind' to one of "
                                             "tide, inflow, wall"):
            make_open_boundaries(harbour, [sea], [{"kind": kind, "amplitude": 1.0}])


def test_an_open_boundary_of_a_kind_that_opens_nothing_is_refused_before_any_file(harbour, tmp_path):
    from automesh.core.open_boundaries import OpenBoundary

    ring = harbour.rings[0]
    for kind in ("wall", "outflow"):
        boundary = OpenBoundary(kind, ring[:5], np.array([[0.0, 1.0], [3600.0, 1.0]]), "x")
        with pytest.raises(ValueError, match=f"of kind '{kind}', which opens no edge"):
            adh.write(tmp_path / "run.2dm", harbour, open_boundaries=[boundary])
        assert not list(tmp_path.iterdir())


def test_every_kind_of_the_table_reaches_the_help_and_the_adapter_fields():
    from automesh.core.open_boundaries import FIELDS, KINDS, kinds_help

    text = kinds_help()
    for kind in KINDS.values():
        assert kind.name in text and kind.written_as in text
        assert all(name in FIELDS for name, _ in kind.fields)


def test_a_series_file_is_read_and_checked(tmp_path):
    good = tmp_path / "tide.csv"
    good.write_text("time,level\n0,0.1\n1800,0.3\n3600,0.2\n")
    np.testing.assert_array_equal(read_series(good, 3600.0), [[0, 0.1], [1800, 0.3], [3600, 0.2]])
    short = tmp_path / "short.csv"
    short.write_text("0 1\n600 2\n")
    with pytest.raises(ValueError, match="extend the series"):
        read_series(short, 3600.0)
    with pytest.raises(ValueError, match="increasing times"):
        bad = tmp_path / "bad.csv"
        bad.write_text("0;1\n0;2\n")
        read_series(bad)
    series = tide_series(0.5, 12.42, 90.0, 1.0, 3600.0)
    assert series[0, 1] == pytest.approx(1.5) and series[-1, 0] >= 3600.0


def test_hotstart_depth_is_surface_minus_bed_negative_where_dry(tmp_path, harbour):
    paths = adh.write(tmp_path / "h.2dm", harbour, water_surface=0.3)
    values = paths["hot"].read_text().split()
    depths = np.array(values[values.index("TS") + 3:-1], dtype=float)
    np.testing.assert_allclose(depths, 0.3 - harbour.bed_elevation)
    land = harbour.bed_elevation > 0.3
    assert (depths[land] < 0).all() and (depths[~land] >= 0).all()


def test_a_3dm_gets_an_empty_faces_file_and_a_shadowing_mesh_is_named(tmp_path, harbour):
    paths = adh.write(tmp_path / "h.3dm", harbour)
    assert paths["faces"] == tmp_path / "h.faces" and paths["faces"].read_text() == ""
    assert adh.shadowing_mesh(tmp_path / "h.2dm") == tmp_path / "h.3dm"
    two = adh.write(tmp_path / "k.2dm", harbour)
    assert "faces" not in two and adh.shadowing_mesh(tmp_path / "k.2dm") is None


def test_files_are_written_with_the_usual_permissions(tmp_path, harbour):
    mask = os.umask(0o022)
    try:
        paths = adh.write(tmp_path / "h.2dm", harbour)
    finally:
        os.umask(mask)
    for path in paths.values():
        assert path.stat().st_mode & 0o777 == 0o644, path


def test_the_golden_bc_passes_the_rules():
    text = (GOLDEN / "tiny.bc").read_text()
    check_bc(text, np.array([1, 2]), np.array([[0, 1, 2], [0, 2, 3]]))
    assert shapely  # the golden files are the tiny mesh of test_adh.py
