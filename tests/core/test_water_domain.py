"""The water the user has (issue 31): a given shoreline is the quality mesh's edge, data gaps are
not islands, depths come from every source in order, and a soundings mesh keeps no element on land.
Measured on the chart-like cases of tools/charts.py with the measures of bench/bench_shore.py."""

import sys
from pathlib import Path

import charts
import numpy as np
import pytest
import shapely
from scipy.spatial import cKDTree

from automesh.core import generate_mesh, mesh_within_boundary
from automesh.core.mesh import ACROSS_GAP, DEPTH_SOURCES, NEAREST, RASTER, SHORE, SOUNDINGS_LINEAR, SOUNDINGS_MEAN
from automesh.core.progress import Progress
from automesh.core.remesh import QualityOptions, quality_mesh
from automesh.core.scatter import CROSSES_LAND, ON_LAND, OUTSIDE_EXTENT
from automesh.core.shoreline import DRY_SHARE, REACH_ELEMENTS, REACH_STEPS, Shoreline, model_water

from ..conftest import needs_gmsh

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
import bench_shore  # noqa: E402
from bench_fidelity import domain_of  # noqa: E402


def logged(messages):
    return Progress(lambda fraction, message: message and messages.append(message))


@pytest.fixture(scope="module")
def chart():
    case = charts.chart()
    shoreline = Shoreline(land=case.land)
    return case, shoreline, generate_mesh(case.xyz, shoreline=shoreline)


@pytest.fixture(scope="module")
def chart_mesh(chart):
    case, shoreline, soundings = chart
    messages = []
    mesh = quality_mesh(soundings, options=QualityOptions(element_size=case.element_size), shoreline=shoreline,
                        progress=logged(messages))
    water = model_water(soundings.boundary, shoreline, REACH_ELEMENTS * case.element_size)[0]
    return mesh, water, messages


def test_the_measure_of_an_edge_on_a_line_takes_chords_and_refuses_shortcuts():
    line = shapely.LineString(np.column_stack([np.linspace(0, 1000, 200), 30 * np.sin(np.linspace(0, 3, 200))]))
    chord = np.array([[[0.0, 0.0], [100.0, float(30 * np.sin(0.3))]]])
    shortcut = np.array([[[0.0, 0.0], [100.0, 60.0]]])  # its far end 50 m off the line
    assert bench_shore.on_lines(chord, line, 100.0).all()
    assert not bench_shore.on_lines(shortcut, line, 100.0).any()


@needs_gmsh
def test_a_given_shoreline_is_the_mesh_edge_and_its_water_is_meshed(chart, chart_mesh):
    case, _, _ = chart
    mesh, water, _ = chart_mesh
    got = bench_shore.shoreline_measures(mesh, water, shapely.boundary(case.land), case.element_size)
    assert got["edge"] >= 99.0, got
    assert got["meshed"] >= 99.0, got
    assert got["off"] < 0.5, got
    assert got["holes"] == "0 of 3", "the three islands of the shoreline, and no hole where the soundings stop"


@needs_gmsh
def test_without_the_shoreline_the_quality_mesh_stops_where_the_soundings_do(chart, chart_mesh):
    case, _, soundings = chart
    _, water, _ = chart_mesh
    before = quality_mesh(soundings, options=QualityOptions(element_size=case.element_size))
    got = bench_shore.shoreline_measures(before, water, shapely.boundary(case.land), case.element_size)
    assert got["edge"] < 60.0 and got["meshed"] < 90.0, got


@needs_gmsh
def test_with_an_extent_the_whole_sheet_is_meshed_and_the_soundings_outside_are_dropped(chart):
    case, _, _ = chart
    sheet = shapely.box(0.0, 1000.0, 10000.0, 8000.0)  # the sheet without its southern kilometre
    shoreline = Shoreline(land=case.land, extent=sheet)
    soundings = generate_mesh(case.xyz, shoreline=shoreline)
    outside = ~shapely.contains_xy(sheet.buffer(1e-6), case.xyz[:, 0], case.xyz[:, 1])
    assert soundings.dropped_reasons.count(OUTSIDE_EXTENT) == int(outside.sum()) > 0
    mesh = quality_mesh(soundings, options=QualityOptions(element_size=case.element_size), shoreline=shoreline)
    water = shapely.intersection(case.water, sheet)
    got = bench_shore.shoreline_measures(mesh, water, shapely.boundary(case.land), case.element_size)
    assert got["edge"] >= 99.0 and got["meshed"] >= 99.0 and got["off"] < 0.5, got


@needs_gmsh
def test_every_sounding_in_the_water_feeds_the_depths_and_none_inside_is_dropped(chart, chart_mesh):
    case, _, soundings = chart
    mesh, _, messages = chart_mesh
    assert soundings.dropped_reasons.count(CROSSES_LAND) > 0, "the creek soundings the soundings mesh left out"
    assert mesh.dropped_rows.size == 0, "every one of them lies in the water the quality mesh fills"
    fed = [m for m in messages if m.startswith("depths:")][0]
    used = int(fed.rsplit(";", 1)[1].split(" of ")[0].replace(",", ""))
    assert fed.endswith(f" of {case.xyz.shape[0]:,} soundings fed the depths") and used >= 0.99 * case.xyz.shape[0], fed


@needs_gmsh
def test_each_node_says_where_its_depth_came_from_and_how_far_the_data_are(chart, chart_mesh):
    case, _, _ = chart
    mesh, _, messages = chart_mesh
    source, distance = mesh.sources()
    depth = mesh.nodes[:, 2]
    nearest = cKDTree(case.xyz[:, :2]).query(mesh.nodes[:, :2])[0]
    np.testing.assert_allclose(distance, nearest, atol=1e-6)
    assert set(np.unique(source)) <= {SOUNDINGS_LINEAR, SOUNDINGS_MEAN, SHORE, ACROSS_GAP, NEAREST}
    assert {SHORE, ACROSS_GAP} <= set(np.unique(source)), "the gaps between the soundings and the shore"
    on_shore = shapely.dwithin(shapely.boundary(case.land), shapely.points(mesh.nodes[:, :2]), 0.05)
    assert (depth[source == SHORE] == 0.0).all() and on_shore[source == SHORE].all()
    assert (depth[source == ACROSS_GAP] >= 0).all() and (depth[source == ACROSS_GAP] <= case.xyz[:, 2].max()).all()
    far = distance > 5 * case.element_size
    assert far.any() and any(m.startswith("warning: ") and "more than 5 elements from any data" in m for m in messages)
    counts = [m for m in messages if m.startswith("depths:")][0]
    assert f"{int((source == SHORE).sum()):,} from the {DEPTH_SOURCES[SHORE]}" in counts


@needs_gmsh
def test_a_depth_raster_gives_the_depths_where_the_soundings_do_not_reach(chart):
    case, shoreline, soundings = chart

    def dem(points):  # a DEM of the bay's south half: 7 m
        return np.where(points[:, 1] < 4000.0, 7.0, np.nan)

    mesh = quality_mesh(soundings, options=QualityOptions(element_size=case.element_size), shoreline=shoreline,
                        raster=dem)
    source, distance = mesh.sources()
    from_dem = source == RASTER
    assert from_dem.any() and (mesh.nodes[from_dem, 2] == 7.0).all() and (distance[from_dem] == 0).all()
    assert (mesh.nodes[from_dem, 1] < 4000.0).all()
    assert (source[mesh.nodes[:, 1] > 4000.0] != RASTER).all()


def test_a_soundings_mesh_with_a_shoreline_keeps_no_element_on_land_and_says_which_it_dropped(chart):
    case, shoreline, soundings = chart
    shares = shoreline.dry_shares(soundings.nodes[soundings.triangles][:, :, :2])
    assert (shares <= DRY_SHARE).all()
    assert bench_shore._dry_before_check(case.xyz, shoreline) > 0, "without the check, triangles across the banks"
    messages = []
    generate_mesh(case.xyz, shoreline=shoreline, progress=logged(messages))
    assert any("more than 1% on land" in m and "dropped" in m for m in messages)
    within = mesh_within_boundary(case.xyz, case.water, shoreline=shoreline)
    assert (shoreline.dry_shares(within.nodes[within.triangles][:, :, :2]) <= DRY_SHARE).all()


def test_the_dry_share_of_an_element_is_the_part_of_its_area_on_land():
    shoreline = Shoreline(land=shapely.box(0.0, 0.0, 10.0, 10.0))
    corners = np.array([[[-10.0, 0.0], [10.0, 0.0], [-10.0, 10.0]],  # a quarter of it on land
                        [[-10.0, 0.0], [-1.0, 0.0], [-10.0, 10.0]]])  # all in the water
    np.testing.assert_allclose(shoreline.dry_shares(corners), [0.25, 0.0], atol=1e-9)


@pytest.mark.parametrize("gap", [150.0, 240.0, 300.0, 400.0])
def test_the_model_area_bridges_a_gap_to_the_shore_up_to_the_reach_whole_and_a_wider_one_not_at_all(gap):
    # The reach is 250 m; a gap is bridged whole up to a quarter more (REACH_STEPS), never in part.
    outline = shapely.box(0.0, 0.0, 3000.0, 1000.0)
    x = np.linspace(-500.0, 3500.0, 400)
    coast = 1000.0 + gap + (80.0 * np.sin(x / 150.0) ** 2 if gap < 200 else 0.0 * x)  # bays where the gap is small
    land = shapely.Polygon(np.vstack([np.column_stack([x, coast]), [[3500.0, 3000.0], [-500.0, 3000.0]]]))
    water, notes = model_water(outline, Shoreline(land=land), reach=250.0)
    gap_water = shapely.difference(shapely.box(0.0, 1000.0, 3000.0, 3000.0), land)
    bridged = shapely.area(shapely.intersection(water, gap_water)) / gap_water.area
    if gap <= 250.0 * (1 + 1 / REACH_STEPS) - 10.0:
        assert bridged > 0.999, "the whole gap, up to the shore and into its bays"
    else:
        assert bridged < 0.001, "a gap wider than the reach is not bridged, not even in part"
    limit = -250.0 * (1 + 1 / REACH_STEPS) - 1.0
    assert water.bounds[0] > limit and water.bounds[1] > -1.0, "the open sea is not grown, but beside the shore"
    assert "beyond the soundings" in notes[0]


@needs_gmsh
def test_data_gaps_shape_no_size_at_a_constant_element_size():
    case = charts.survey_with_gaps()
    soundings = generate_mesh(case.xyz)
    assert len(soundings.rings) > 20, "the gaps are holes of the soundings mesh"
    messages = []
    mesh = quality_mesh(soundings, options=QualityOptions(element_size=100.0), progress=logged(messages))
    xy = mesh.nodes[:, :2]
    edges = np.hypot(*(xy[mesh.triangles[:, [1, 2, 0]]] - xy[mesh.triangles]).reshape(-1, 2).T)
    assert abs(np.median(edges) / 100.0 - 1.0) <= 0.10
    assert any("islands smaller than 4 elements meshed over" in m for m in messages)
    domain = domain_of(xy, mesh.triangles)
    assert not shapely.contains_xy(domain, mesh.dropped_xyz[:, 0], mesh.dropped_xyz[:, 1]).any()


def test_without_a_shoreline_the_log_says_where_the_data_leave_holes():
    case = charts.survey_with_gaps()
    messages = []
    generate_mesh(case.xyz, progress=logged(messages))
    assert any("holes in the soundings' outline" in m and "cannot tell apart" in m for m in messages)


def test_a_shoreline_that_drops_more_than_1_percent_as_on_land_is_a_warning():
    case = charts.chart()
    shifted = shapely.affinity.translate(case.land, 0.0, -600.0)  # a coastline 600 m off (another datum)
    messages = []
    mesh = generate_mesh(case.xyz, shoreline=Shoreline(land=shifted), progress=logged(messages))
    assert mesh.dropped_reasons.count(ON_LAND) > 0.01 * case.xyz.shape[0]
    assert any(m.startswith("warning: ") and "shifted" in m for m in messages)
    quiet = []
    generate_mesh(case.xyz, shoreline=Shoreline(land=case.land), progress=logged(quiet))
    assert not any(m.startswith("warning: ") for m in quiet)
