"""The model-ready mesh (NODES=1): Gmsh's quality mesh of the water, sized and with depths from
the soundings. Gmsh is optional: these tests skip, saying so, where it cannot run."""

import time
from types import SimpleNamespace

import numpy as np
import pytest
import shapely

from automesh.core import generate_mesh
from automesh.core.engine import pythoncdt_version
from automesh.core.mesh import NO_ROW, triangle_quality
from automesh.core.progress import Cancelled, Progress
from automesh.core.remesh import QualityOptions, gmsh_mesher, quality_mesh
from automesh.core.remesh import report as rp
from automesh.core.remesh.depths import node_depths
from automesh.core.remesh.sizing import CHANNEL_MARGIN, shore_disks, shore_samples, width_limit
from automesh.core.topology import signed_areas

from ..conftest import needs_cdt, needs_dask, needs_gmsh

ORIGIN = np.array([500000.0, 4500000.0])


def linear_bed(xy):
    """A bed whose linear interpolation is exact anywhere: 2 m plus 1 m per 100 m east, 0.5 north."""
    local = xy - ORIGIN
    return 2.0 + 0.01 * local[:, 0] + 0.005 * local[:, 1]


def basin_and_channel(spacing=20.0, seed=3):
    """Soundings over a 2 km square basin with a 1 km channel 150 m wide leaving it and a 400 m
    island in the basin; ``(xyz (n, 3), water polygon)``."""
    basin = shapely.box(0, 0, 2000, 2000)
    channel = shapely.box(2000, 900, 3000, 1050)
    island = shapely.box(800, 800, 1200, 1200)
    water = shapely.difference(shapely.union(basin, channel), island)
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(0, 3000 + spacing / 2, spacing), np.arange(0, 2000 + spacing / 2, spacing))
    xy = np.column_stack([x.ravel(), y.ravel()]) + rng.normal(0, spacing * 0.05, (x.size, 2))
    xy = xy[shapely.contains_xy(water, xy[:, 0], xy[:, 1])]
    xy = xy + ORIGIN
    return np.column_stack([xy, linear_bed(xy)]), shapely.affinity.translate(water, *ORIGIN)


@pytest.fixture(scope="module")
def soundings():
    xyz, _ = basin_and_channel()
    return xyz, generate_mesh(xyz)


@pytest.fixture(scope="module")
def constant(soundings):
    messages = []
    mesh = quality_mesh(soundings[1], options=QualityOptions(element_size=60.0),
                        progress=Progress(lambda f, m: messages.append(m)))
    return mesh, messages


@needs_gmsh
def test_a_constant_size_mesh_is_valid_well_shaped_and_sized(soundings, constant):
    mesh, _ = constant
    xy = mesh.nodes[:, :2]
    assert (signed_areas(xy - xy.mean(axis=0), mesh.triangles) > 0).all(), "counter-clockwise"
    shape = rp.shape_report(mesh)
    assert shape["share_25"] >= 0.99 and shape["under_10"] == 0 and shape["median_angle"] >= 40
    sizes = rp.size_report(mesh, 0.25)
    assert abs(sizes["median_edge"] / 60.0 - 1) < 0.1
    # No overlaps: the elements' areas add up to the area of their union.
    polygons = shapely.polygons(xy[mesh.triangles])
    assert shapely.area(polygons).sum() == pytest.approx(shapely.union_all(polygons).area, rel=1e-9)
    assert len(mesh.rings) == 2, "the shore and the island, each a node string"


@needs_gmsh
def test_three_elements_across_the_channel_and_the_boundary_is_followed(soundings, constant):
    mesh, _ = constant
    domain = soundings[1].boundary
    channels = rp.channel_report(mesh, domain, 12.0)
    assert channels["channel_points"] > 50 and channels["share_across"] >= 0.95 and channels["p1_across"] > 2.5
    middle = np.array([[2500.0, 975.0]]) + ORIGIN
    element, _ = rp.Locator(mesh.nodes[:, :2], mesh.triangles).locate(middle)
    assert 150.0 / rp.element_sizes(mesh.nodes[:, :2], mesh.triangles)[element[0]] >= 3.0
    fit = rp.fit_report(mesh, domain)
    assert fit["fit_max_elements"] <= 0.5 and fit["area_outside"] < 0.01
    assert fit["elements_outside"] <= 2e-3 * mesh.triangles.shape[0], "a sliver across a notch at most"


@needs_gmsh
@pytest.mark.parametrize("method", ["linear", "mean"])
def test_depths_are_exact_on_a_linear_bed_and_no_sounding_inside_is_dropped(soundings, method):
    xyz, nodes_mesh = soundings
    messages = []
    mesh = quality_mesh(nodes_mesh, options=QualityOptions(element_size=60.0, depth_method=method),
                        progress=Progress(lambda f, m: messages.append(m)))
    error = np.abs(mesh.nodes[:, 2] - linear_bed(mesh.nodes[:, :2]))
    boundary = np.zeros(mesh.nodes.shape[0], dtype=bool)
    boundary[np.concatenate(mesh.rings)] = True
    inside = 1e-6 if method == "linear" else 0.15  # a mean over half an element: 1 cm per metre of slope
    assert np.median(error[~boundary]) < min(inside, 0.05) and error[~boundary].max() < inside
    assert error[boundary].max() < 3 * inside + 0.05, "on the shore, within the soundings' reach"
    assert (mesh.node_rows == NO_ROW).all()
    assert nodes_mesh.dropped_rows.tolist() == mesh.dropped_rows.tolist() == []
    assert any("soundings fed the depths" in m for m in messages if m)


@needs_gmsh
def test_the_same_input_gives_the_same_mesh(soundings, constant):
    again = quality_mesh(soundings[1], options=QualityOptions(element_size=60.0))
    assert np.array_equal(again.nodes, constant[0].nodes) and np.array_equal(again.triangles, constant[0].triangles)


@needs_gmsh
def test_depth_sizing_is_finer_in_shallow_water_and_graded():
    xyz, _ = basin_and_channel(spacing=25.0)
    mesh = quality_mesh(generate_mesh(xyz), options=QualityOptions(element_size=80.0, size_mode="depth",
                                                                    channel_elements=0))
    sizes = rp.element_sizes(mesh.nodes[:, :2], mesh.triangles)
    depth = mesh.nodes[mesh.triangles, 2].mean(axis=1)
    shallow, deep = depth < np.percentile(depth, 20), depth > np.percentile(depth, 80)
    assert np.median(sizes[shallow]) < 0.8 * np.median(sizes[deep])
    assert rp.size_report(mesh, 0.25)["graded_pairs"] >= 0.95
    assert rp.shape_report(mesh)["share_25"] >= 0.99


@needs_gmsh
def test_a_coarse_mesh_over_a_dense_noisy_survey_takes_the_mean():
    xyz, _ = basin_and_channel(spacing=10.0)
    noise = np.random.default_rng(5).normal(0, 0.5, xyz.shape[0])
    noisy = xyz.copy()
    noisy[:, 2] += noise
    soundings_mesh = generate_mesh(noisy)
    means = quality_mesh(soundings_mesh, options=QualityOptions(element_size=100.0))
    linear = quality_mesh(soundings_mesh, options=QualityOptions(element_size=100.0, depth_method="linear"))
    truth = linear_bed(means.nodes[:, :2])
    assert np.abs(means.nodes[:, 2] - truth).mean() < 0.5 * np.abs(linear.nodes[:, 2] - truth).mean()


@needs_gmsh
def test_small_islands_and_narrow_water_are_left_out_and_reported():
    xyz, water = basin_and_channel(spacing=10.0)
    # A 30 m islet: with 60 m elements, smaller than four elements.
    islet = shapely.affinity.translate(shapely.box(300, 300, 330, 330), *ORIGIN)
    keep = ~shapely.contains_xy(islet.buffer(5), xyz[:, 0], xyz[:, 1])
    soundings_mesh = generate_mesh(xyz[keep])
    assert len(soundings_mesh.rings) == 3, "the soundings mesh has the islet's hole"
    messages = []
    mesh = quality_mesh(soundings_mesh, options=QualityOptions(element_size=60.0),
                        progress=Progress(lambda f, m: messages.append(m or "")))
    assert len(mesh.rings) == 2
    assert any("island smaller than 4 elements meshed over" in m for m in messages)


def test_width_limit_follows_the_channel_and_ignores_open_water():
    water = shapely.union(shapely.box(0, 0, 2000, 2000), shapely.box(2000, 900, 3000, 1050))
    samples, _ = shore_samples(water, 5.0)
    disks = shore_disks(samples, water)
    points = np.array([[2500.0, 975.0], [2500.0, 910.0], [1000.0, 1000.0], [20.0, 1000.0]])
    limit = width_limit(points, disks, 3, cap=3 * 400.0)
    assert limit[0] == pytest.approx(150.0 / (3 * CHANNEL_MARGIN), rel=0.02)
    assert limit[1] == pytest.approx(150.0 / (3 * CHANNEL_MARGIN), rel=0.02), "the whole width, not the distance to the shore"
    assert np.isinf(limit[2]) and np.isinf(limit[3]), "open water, even at its shore"


def test_the_channel_walk_finished_at_once_gives_the_widths_of_the_whole_walk(monkeypatch):
    # Straight shores sampled evenly make chains of thin dry disks that the walk follows a
    # layer a round; the points still walking are finished from every wet disk at once. Either
    # way the same widths, whenever the finish starts and however many disks it asks at a time.
    from automesh.core.remesh import sizing

    angle = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    island = shapely.Polygon(np.column_stack([1200 + 150 * np.cos(angle), 1000 + 150 * np.sin(angle)]))
    water = shapely.difference(shapely.union_all([shapely.box(0, 0, 2000, 2000), shapely.box(2000, 900, 3000, 1050),
                                                  shapely.box(2950, 1050, 3000, 2500)]), island)
    samples, _ = shore_samples(water, 5.0)
    disks = shore_disks(samples, water)
    points = np.vstack([disks.centres, np.random.default_rng(6).uniform([0, 0], [3000, 2500], (3000, 2))])
    cap = 3 * 200.0  # the basin is wider: its points are wide, the channels' are not
    monkeypatch.setattr(sizing, "TAIL_ROUNDS", 10**9)  # the whole walk, a layer a round
    walked = width_limit(points, disks, 3, cap=cap)
    across = np.where(disks.across, disks.radii, 0.0)
    walked_widest = sizing.widest_covering(points, disks, 2 * disks.radii, cap, also=across)
    for rounds, disks_at_a_time in ((0, 10**6), (3, 50)):
        monkeypatch.setattr(sizing, "TAIL_ROUNDS", rounds)
        monkeypatch.setattr(sizing, "TAIL_POINTS", 10**9)
        monkeypatch.setattr(sizing, "FINISH_DISKS", disks_at_a_time)
        assert np.array_equal(width_limit(points, disks, 3, cap=cap), walked)
        widest = sizing.widest_covering(points, disks, 2 * disks.radii, cap, also=across)
        finite = np.isfinite(walked_widest[0])  # a wide point's "also" is whatever the walk met first
        assert np.array_equal(widest[0], walked_widest[0]) and np.array_equal(widest[1][finite], walked_widest[1][finite])
    assert np.isfinite(walked).any() and np.isinf(walked_widest[0]).any()


def test_the_shore_disks_locate_points_as_qhull_does():
    from scipy.spatial import Delaunay

    # Straight shores sampled evenly (cocircular samples everywhere) and a curved island.
    angle = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    island = shapely.Polygon(np.column_stack([1200 + 150 * np.cos(angle), 1000 + 150 * np.sin(angle)]))
    water = shapely.difference(shapely.union(shapely.box(0, 0, 2000, 2000), shapely.box(2000, 900, 3000, 1050)), island)
    samples, _ = shore_samples(water, 10.0)
    disks = shore_disks(samples, water)
    assert (signed_areas(disks.points, disks.triangles) > 0).all()
    points = np.random.default_rng(4).uniform([-100, -100], [3100, 2100], (20000, 2)) - disks.origin
    found = disks.locate(points)
    qhull = Delaunay(disks.points).find_simplex(points)
    assert np.array_equal(found >= 0, qhull >= 0)  # the same hull
    inside = found >= 0
    corners = disks.points[disks.triangles[found[inside]]]
    for k in range(3):
        a, b = corners[:, k], corners[:, (k + 1) % 3]
        p = points[inside]
        assert (((b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[:, 0] - a[:, 0])) >= -1e-6).all()


def test_a_corner_of_the_water_is_no_channel_but_a_sharp_wedge_is():
    box = shapely.box(0, 0, 2000, 2000)
    wedge = shapely.Polygon([(0, 0), (2000, 0), (2000, 2000 * np.tan(np.radians(20.0)))])  # a 20 degree tip
    for water, point, narrow in ((box, [8.0, 8.0], False), (wedge, [60.0, 8.0], True)):
        samples, _ = shore_samples(water, 2.0)
        limit = width_limit(np.array([point]), shore_disks(samples, water), 3, cap=3 * 400.0)
        assert np.isfinite(limit[0]) == narrow, (water.wkt[:30], limit)


def test_water_too_narrow_for_three_elements_gets_one_across_and_the_rest_is_left_alone():
    from automesh.core.remesh.sizing import channel_disks, narrow_water_limit

    # A 40 m creek off a basin: with a 20 m minimum, three across needs 60 m, so the creek is
    # outside the reach of that rule and gets at most its width; the basin and its shore nothing.
    water = shapely.union(shapely.box(0, 0, 2000, 2000), shapely.box(2000, 900, 3000, 940))
    samples, _ = shore_samples(water, 10.0)
    wide = channel_disks(water, 3 * 20.0, 10.0).domain
    points = np.array([[2500.0, 920.0], [2500.0, 900.0], [2990.0, 920.0], [1000.0, 1000.0], [1000.0, 0.0],
                       [2000.0, 1500.0]])
    limit = narrow_water_limit(points, water, samples, wide, 3 * 20.0, 20.0)
    assert limit[0] == pytest.approx(40.0 / CHANNEL_MARGIN, rel=0.05)  # disks through samples 10 m apart
    assert limit[1] == pytest.approx(40.0 / CHANNEL_MARGIN, rel=0.05), "on the creek's bank too"
    assert limit[2] >= 20.0, "never under the minimum, even at the creek's head"
    assert np.isinf(limit[3:]).all(), "open water, its shore and its corners"


def test_node_depths_choose_linear_or_mean_by_the_element_size():
    xy = np.random.default_rng(1).random((4000, 2)) * 1000
    from automesh.core.triangulate import triangulate

    triangles = triangulate(xy).triangles
    xyz = np.column_stack([xy, xy[:, 0] * 0.01])
    points = np.array([[500.0, 500.0], [250.0, 750.0]])
    depth, averaged, used = node_depths(xyz, triangles, points, np.array([5.0, 200.0]), np.full(4000, 16.0))
    assert averaged.tolist() == [False, True]
    assert depth[0] == pytest.approx(5.0, abs=1e-9)
    assert depth[1] == pytest.approx(2.5, abs=0.3)
    assert used.size > 10


@pytest.mark.parametrize("options, words", [
    (QualityOptions(size_mode="waves"), "unknown size mode"),
    (QualityOptions(min_size=50, max_size=10), "MIN_SIZE (50 m) is larger than MAX_SIZE"),
    (QualityOptions(element_size=-1), "ELEMENT_SIZE must be zero"),
    (QualityOptions(grading=5), "GRADING must be between"),
    (QualityOptions(channel_elements=2.5), "CHANNEL_ELEMENTS must be a whole number"),
    (QualityOptions(depth_method="nearest"), "unknown depth method"),
])
def test_bad_options_say_which_parameter_and_what_to_give(soundings, options, words):
    with pytest.raises(ValueError, match=words.replace("(", r"\(").replace(")", r"\)")):
        quality_mesh(soundings[1], options=options)


def test_without_gmsh_the_error_says_how_to_install_it(soundings, monkeypatch):
    from automesh.core import engine

    monkeypatch.setenv("AUTOMESH_PYTHON", "/bin/false")
    gmsh_mesher.gmsh_version.cache_clear()
    try:
        with pytest.raises(ValueError, match="needs Gmsh.*pip install gmsh"):
            quality_mesh(soundings[1], options=QualityOptions(element_size=60.0, engine="gmsh"))
        if pythoncdt_version():  # MESHER automatic: the lattice engine meshes, and the log says why
            notes = []
            mesh = quality_mesh(soundings[1], options=QualityOptions(element_size=60.0, size_mode="depth"),
                                progress=Progress(lambda fraction, message: notes.append(message or "")))
            assert mesh.triangles.shape[0] > 100
            assert any(note.startswith("Gmsh is not available") and "lattice engine" in note for note in notes)
            assert any(note.startswith("lattice engine (PythonCDT):") for note in notes)
        monkeypatch.setattr(engine, "pythoncdt_version", lambda: None)
        with pytest.raises(ValueError, match="needs Gmsh or PythonCDT.*pip install gmsh"):
            quality_mesh(soundings[1], options=QualityOptions(element_size=60.0))
        with pytest.raises(ValueError, match="lattice engine.*needs PythonCDT.*pip install pythoncdt"):
            quality_mesh(soundings[1], options=QualityOptions(element_size=60.0, engine="lattice"))
    finally:
        monkeypatch.delenv("AUTOMESH_PYTHON")
        gmsh_mesher.gmsh_version.cache_clear()


@needs_cdt
@needs_gmsh
def test_the_automatic_mesher_is_the_lattice_for_one_size_and_gmsh_for_graded_water(soundings):
    def engine_of(options):
        notes = []
        quality_mesh(soundings[1], options=options, progress=Progress(lambda fraction, message: notes.append(message)))
        return next(note.split(":")[0] for note in notes if note and note.endswith(" elements") and ":" in note)

    assert engine_of(QualityOptions(element_size=60.0, min_size=60.0, max_size=60.0)) == "lattice engine (PythonCDT)"
    assert engine_of(QualityOptions(element_size=60.0)).startswith("Gmsh ")
    assert engine_of(QualityOptions(element_size=60.0, min_size=60.0, max_size=60.0, engine="gmsh")).startswith("Gmsh ")
    assert engine_of(QualityOptions(element_size=60.0, engine="lattice")) == "lattice engine (PythonCDT)"


@needs_gmsh
def test_a_cancelled_run_stops_the_mesher(soundings):
    state = {"meshing": False}

    def on_progress(fraction, message):
        state["meshing"] = state["meshing"] or fraction > 0.2

    with pytest.raises(Cancelled):
        quality_mesh(soundings[1], options=QualityOptions(element_size=5.0),
                     progress=Progress(on_progress, lambda: state["meshing"]))


@needs_gmsh
def test_quality_meets_the_human_mesh_on_every_element():
    xyz, _ = basin_and_channel(spacing=30.0)
    mesh = quality_mesh(generate_mesh(xyz), options=QualityOptions(size_mode="data"))
    angles = triangle_quality(mesh.nodes[:, :2], mesh.triangles)["min_angle"]
    assert np.percentile(angles, 1) >= 25.0


@needs_gmsh
@pytest.mark.parametrize("workers", [2, 3])
def test_strips_meshed_on_several_cores_join_into_one_conforming_mesh(soundings, constant, monkeypatch, workers):
    from automesh.core.topology import boundary_edges

    monkeypatch.setattr(gmsh_mesher, "strip_count", lambda expected: workers)
    whole, _ = constant
    split = quality_mesh(soundings[1], options=QualityOptions(element_size=60.0))
    assert np.unique(split.nodes[:, :2], axis=0).shape[0] == split.nodes.shape[0]
    assert len(split.rings) == len(whole.rings)  # no seam left open
    assert boundary_edges(split.triangles).shape[0] == pytest.approx(boundary_edges(whole.triangles).shape[0], rel=0.02)
    areas = signed_areas(split.nodes[:, :2] - split.nodes[:, :2].mean(axis=0), split.triangles)
    assert (areas > 0).all()
    assert areas.sum() == pytest.approx(signed_areas(whole.nodes[:, :2] - whole.nodes[:, :2].mean(axis=0),
                                                     whole.triangles).sum(), rel=1e-4)  # shore vertices moved onto cuts
    assert split.triangles.shape[0] == pytest.approx(whole.triangles.shape[0], rel=0.03)
    assert (split.quality["min_angle"] >= 25).mean() >= 0.99


@needs_gmsh
def test_more_strips_than_cores_run_a_core_s_worth_at_a_time_here(soundings, monkeypatch):
    from automesh.core.tasks import local_cores

    monkeypatch.setattr(gmsh_mesher, "strip_count", lambda expected: 5)
    at_once, waited = [], gmsh_mesher._wait
    monkeypatch.setattr(gmsh_mesher, "_wait", lambda processes, *args: (at_once.append(len(processes)),
                                                                         waited(processes, *args)))
    mesh = quality_mesh(soundings[1], options=QualityOptions(element_size=60.0, engine="gmsh"))
    assert sum(at_once) == 5 and max(at_once) == min(local_cores(), gmsh_mesher.MAX_WORKERS)
    assert np.unique(mesh.nodes[:, :2], axis=0).shape[0] == mesh.nodes.shape[0]


@needs_gmsh
@needs_dask
def test_strips_run_as_dask_tasks_make_the_very_mesh_made_here(soundings, monkeypatch):
    from automesh.core.tasks import Cluster

    monkeypatch.setattr(gmsh_mesher, "strip_count", lambda expected: 3)
    options = QualityOptions(element_size=60.0, engine="gmsh")
    here = quality_mesh(soundings[1], options=options)
    messages = []
    on_dask = quality_mesh(soundings[1], options=options, cluster=Cluster(workers=2),
                           progress=Progress(lambda f, m: messages.append(m)))
    assert np.array_equal(here.nodes, on_dask.nodes) and np.array_equal(here.triangles, on_dask.triangles)
    assert any(m and m.startswith("Gmsh: 3 strips") and "local Dask cluster of 2" in m for m in messages)


@needs_gmsh
@needs_dask
def test_a_cancel_stops_the_gmsh_processes_of_dask_tasks(soundings, monkeypatch):
    import psutil

    from automesh.core.tasks import Cluster

    monkeypatch.setattr(gmsh_mesher, "strip_count", lambda expected: 2)
    state = {"since": None, "gmsh": []}

    def on_progress(fraction, message):
        if fraction is not None and fraction > 0.2 and state["since"] is None:
            state["since"] = time.perf_counter()

    def cancelled():
        if state["since"] is None or time.perf_counter() - state["since"] <= 1.0:
            return False
        if not state["gmsh"]:  # this run's Gmsh processes (its workers' children), when it is cancelled
            state["gmsh"] = [p for p in psutil.Process().children(recursive=True)
                             if "gmsh_worker.py" in " ".join(p.cmdline())]
        return True

    with pytest.raises(Cancelled):
        quality_mesh(soundings[1], options=QualityOptions(element_size=4.0, engine="gmsh"),  # minutes of work
                     cluster=Cluster(workers=2), progress=Progress(on_progress, cancelled))
    assert time.perf_counter() - state["since"] < 15.0
    assert len(state["gmsh"]) == 2  # both strips were meshing
    time.sleep(1.0)
    left = [p for p in state["gmsh"] if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    assert not left, "a Gmsh process outlived the cancelled run"


def test_smoothing_moves_free_nodes_towards_the_size_and_keeps_every_element_sound():
    from scipy.spatial import Delaunay

    from automesh.core.remesh.smoothing import MIN_ANGLE, odt_smoothed
    from automesh.core.topology import boundary_rings, orient_counter_clockwise

    rng = np.random.default_rng(1)
    x, y = np.meshgrid(np.linspace(0, 100, 21), np.linspace(0, 100, 21))
    xy = np.column_stack([x.ravel(), y.ravel()])
    inner = (xy > 0).all(axis=1) & (xy < 100).all(axis=1)
    xy[inner] += rng.uniform(-1.2, 1.2, (int(inner.sum()), 2))  # a 5 m grid, shaken
    xy += ORIGIN
    triangles = orient_counter_clockwise(xy - ORIGIN, Delaunay(xy - ORIGIN).simplices)
    fixed = np.zeros(xy.shape[0], dtype=bool)
    for ring in boundary_rings(xy, triangles):
        fixed[ring] = True
    moved = odt_smoothed(xy, triangles, np.full(xy.shape[0], 5.0), fixed)

    assert np.array_equal(moved[fixed], xy[fixed]) and not np.array_equal(moved, xy)
    assert (signed_areas(moved, triangles) > 0).all()
    before = triangle_quality(xy, triangles)["min_angle"]
    after = triangle_quality(moved, triangles)["min_angle"]
    assert (after >= np.minimum(before, MIN_ANGLE) - 1e-9).all()
    scatter = lambda p: np.std(np.log(rp.element_sizes(p, triangles)))  # noqa: E731
    assert scatter(moved) < 0.7 * scatter(xy), "the element sizes closer to the 5 m asked"
    graded = lambda p: rp.size_report(SimpleNamespace(nodes=p, triangles=triangles), 0.1)["graded_pairs"]  # noqa: E731
    assert graded(moved) > graded(xy) + 0.1
    assert np.array_equal(moved, odt_smoothed(xy, triangles, np.full(xy.shape[0], 5.0), fixed))


def test_a_neck_the_opening_leaves_between_two_basins_is_cut_and_reported():
    from automesh.core.remesh.domain import open_domain

    # Two round basins whose shores all but touch: a neck 4.5 m wide, which an opening by any
    # disk keeps (each side is a big disk), and whose shore vertices would face across it.
    basins = shapely.union(shapely.Point(0, 0).buffer(100, quad_segs=64), shapely.Point(199.95, 0).buffer(100, quad_segs=64))
    opened, notes = open_domain(basins, min_size=20.0)
    assert len(getattr(opened, "geoms", [opened])) == 2
    assert any("1 neck of water narrower than 7 m cut" in note for note in notes)
    assert opened.area > 0.99 * basins.area
    wide, notes = open_domain(shapely.union(basins, shapely.box(80, -10, 120, 10)), min_size=20.0)
    assert len(getattr(wide, "geoms", [wide])) == 1 and not any("neck" in note for note in notes)


@needs_gmsh
def test_a_spike_of_land_into_the_water_gets_a_vertex_at_its_tip_and_no_sliver():
    # A wedge of land 2 degrees wide reaching 600 m into a basin (a thin strip carved between two
    # survey lines): a chord across its tip would join its two sides with slivers.
    xyz, _ = basin_and_channel()
    tip = ORIGIN + [1500.0, 1400.0]
    wedge = shapely.Polygon([tip, ORIGIN + [1490.0, 2001.0], ORIGIN + [1510.0, 2001.0]])
    domain = shapely.difference(shapely.affinity.translate(shapely.box(0, 0, 2000, 2000), *ORIGIN), wedge)
    mesh = quality_mesh(generate_mesh(xyz), domain=domain, options=QualityOptions(element_size=60.0))
    boundary = np.concatenate([np.asarray(ring) for ring in mesh.rings])
    assert np.hypot(*(mesh.nodes[boundary, :2] - tip).T).min() < 1e-6
    assert rp.shape_report(mesh)["under_10"] == 0
    assert rp.fit_report(mesh, domain)["elements_outside"] == 0  # the chord across the tip covered land


@needs_gmsh
def test_the_blunt_end_of_a_levee_keeps_both_its_corners_on_the_ring():
    # A levee 36 m wide (under half an element) reaching 600 m into a basin, its end square: the
    # tips rule puts a vertex on one corner of the end; a chord from it past the other corner
    # would cut the land off and cover it with an element.
    xyz, _ = basin_and_channel()
    corners = [ORIGIN + [1482.0, 1400.0], ORIGIN + [1518.0, 1400.0]]
    levee = shapely.Polygon([corners[0], corners[1], ORIGIN + [1518.0, 2001.0], ORIGIN + [1482.0, 2001.0]])
    domain = shapely.difference(shapely.affinity.translate(shapely.box(0, 0, 2000, 2000), *ORIGIN), levee)
    mesh = quality_mesh(generate_mesh(xyz), domain=domain, options=QualityOptions(element_size=80.0))
    boundary = mesh.nodes[np.concatenate([np.asarray(ring) for ring in mesh.rings]), :2]
    for corner in corners:  # within the opening's polygonal rounding
        assert np.hypot(*(boundary - corner).T).min() < 0.5
    fit = rp.fit_report(mesh, domain)
    assert fit["elements_outside"] == 0 and fit["fit_max_elements"] < 0.5
    assert rp.shape_report(mesh)["under_10"] == 0


def test_a_land_corner_gets_a_ring_vertex_only_where_its_edges_stay_long_enough():
    from automesh.core.remesh.rings import LAND_CORNER_SHORTEST, resample_polygon
    from automesh.core.remesh.sizing import SizeField

    box = [(0.0, 0.0), (2000.0, 0.0), (2000.0, 2000.0), (0.0, 2000.0)]
    size = SizeField(points=np.array(box), triangles=np.array([[0, 1, 2], [0, 2, 3]]), values=np.full(4, 80.0))
    for width, both in ((36.0, True), (12.0, False)):  # the levee's end: 0.45 and 0.15 of an element
        corners = np.array([[1000.0 - width / 2, 1400.0], [1000.0 + width / 2, 1400.0]])
        levee = shapely.Polygon([*corners, (1000.0 + width / 2, 2001.0), (1000.0 - width / 2, 2001.0)])
        resampled, done = resample_polygon(shapely.difference(shapely.Polygon(box), levee), size)
        assert done
        ring = np.vstack([np.asarray(resampled.exterior.coords)] + [np.asarray(r.coords) for r in resampled.interiors])
        on_corner = [np.hypot(*(ring[:, :2] - corner).T).min() < 1e-6 for corner in corners]
        assert all(on_corner) == both and any(on_corner)
        edges = np.hypot(*np.diff(np.asarray(resampled.exterior.coords), axis=0).T)
        assert edges.min() >= LAND_CORNER_SHORTEST * 80.0 - 1e-6


def test_a_stalled_gmsh_worker_is_stopped_with_advice(monkeypatch):
    import subprocess
    import sys
    import time

    monkeypatch.setattr(gmsh_mesher, "STALL_SECONDS", 1.0)
    monkeypatch.setattr(gmsh_mesher, "STALL_FACTOR", 1.0)
    stalled = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    started = time.perf_counter()
    with pytest.raises(ValueError, match="had not finished meshing.*try without BREAKLINES"):
        gmsh_mesher._wait([stalled], Progress(), expected=100.0)
    assert time.perf_counter() - started < 10.0
    assert stalled.poll() is not None, "the worker was killed"


def test_the_opened_domain_is_polygons_only_where_the_opening_touches_the_shore(monkeypatch):
    """Where the opened water touches the detected shore along an edge (the Coos Bay survey), the
    overlay of the two adds that edge as a line, which the size field cannot walk."""
    from automesh.core.remesh import domain as dm

    shore = shapely.box(0, 0, 10, 10)
    touching = shapely.MultiPolygon([shapely.box(2, 2, 8, 8), shapely.box(10, 0, 12, 10)])
    monkeypatch.setattr(dm, "_cut_necks", lambda opened, radius: (touching, []))
    opened, _ = dm.open_domain(shore, 1.0)
    assert opened.geom_type in ("Polygon", "MultiPolygon") and opened.equals(shapely.box(2, 2, 8, 8))


def test_a_strip_cut_beside_a_corner_of_the_shore_moves_aside_rather_than_squeeze_an_element():
    """Where a cut between strips crossed a ring just beside a corner (which may not move onto
    the cut), the vertex added there made an edge a seventh of an element long, and a sliver
    (9.2 degrees, on the Coos Bay survey by depth)."""
    from scipy.spatial import Delaunay

    from automesh.core.remesh.sizing import SizeField
    from automesh.core.remesh.strips import cut_positions, strips

    gx, gy = np.meshgrid(np.arange(0.0, 210.0, 10.0), np.arange(-10.0, 130.0, 10.0))
    points = np.column_stack([gx.ravel(), gy.ravel()])
    size = SizeField(points=points, triangles=Delaunay(points).simplices, values=np.full(len(points), 10.0))
    cut = cut_positions(size, shapely.box(0, 0, 200, 100), 2)[0]
    top = cut + 1.5 + 10.0 * np.arange(-9, 10)
    top = top[(top > 1.0) & (top < 199.0)]
    shore = [(0.0, 0.0), (200.0, 0.0), (200.0, 100.0)] + [(x, 103.0 if abs(x - cut - 1.5) < 1e-9 else 100.0)
                                                          for x in top[::-1]] + [(0.0, 100.0)]
    pieces, cuts = strips(shapely.Polygon(shore), size, 2)
    edges = [np.hypot(*np.diff(np.asarray(ring.coords), axis=0).T) for strip in pieces for polygon in strip
             for ring in (polygon.exterior, *polygon.interiors)]
    assert np.concatenate(edges).min() > 0.3 * 10.0 and cuts[0] != cut


@needs_gmsh
def test_element_size_0_says_what_it_is_and_how_many_nodes_came_of_it(soundings):
    # ELEMENT_SIZE=0 is the data's mean density: a uniform mesh at that size would have as many
    # nodes as there are soundings; the shore, channels and grading add nodes, and the log says how many.
    xyz, mesh = soundings
    messages = []
    quality = quality_mesh(mesh, options=QualityOptions(), progress=Progress(lambda f, m: messages.append(m or "")))
    note = next(m for m in messages if m.startswith("element size "))
    assert f"would have as many nodes as there are data points ({mesh.nodes.shape[0]:,})" in note
    count = next(m for m in messages if m.startswith("quality mesh: ") and " nodes (" in m)
    ratio = quality.nodes.shape[0] / mesh.nodes.shape[0]
    assert f"{quality.nodes.shape[0]:,} nodes ({ratio:.2f} times the {mesh.nodes.shape[0]:,} data points)" in count
    assert 0.8 < ratio < 2.0


def test_smoothing_a_random_mesh_takes_back_every_move_that_spoils_an_element():
    from scipy.spatial import Delaunay

    from automesh.core.remesh.smoothing import MIN_ANGLE, odt_smoothed
    from automesh.core.topology import boundary_rings, orient_counter_clockwise

    xy = np.random.default_rng(4).random((3000, 2)) * 1000.0  # random Delaunay: thin elements everywhere
    triangles = orient_counter_clockwise(xy, Delaunay(xy).simplices)
    fixed = np.zeros(xy.shape[0], dtype=bool)
    for ring in boundary_rings(xy, triangles):
        fixed[ring] = True
    moved = odt_smoothed(xy, triangles, np.full(xy.shape[0], 18.0), fixed)
    before = triangle_quality(xy, triangles)["min_angle"]
    after = triangle_quality(moved, triangles)["min_angle"]
    assert (signed_areas(moved, triangles) > 0).all()
    assert (after >= np.minimum(before, MIN_ANGLE) - 1e-9).all()
    stayed = (moved == xy).all(axis=1) & ~fixed
    assert stayed.any() and (~stayed & ~fixed).any(), "moves taken back and moves kept, both"


@needs_cdt
@pytest.mark.parametrize("mode", ["constant", "depth"])
def test_the_lattice_engine_meshes_without_gmsh_as_well_shaped_and_graded(soundings, mode, monkeypatch):
    # Gmsh absent: the lattice engine needs only PythonCDT.
    monkeypatch.setattr(gmsh_mesher, "gmsh_version", lambda: (None, "not installed (test)"))
    xyz, nodes_mesh = soundings
    options = QualityOptions(element_size=60.0, size_mode=mode, engine="lattice", depth_method="linear")
    mesh = quality_mesh(nodes_mesh, options=options)
    xy = mesh.nodes[:, :2]
    assert (signed_areas(xy - xy.mean(axis=0), mesh.triangles) > 0).all(), "counter-clockwise"
    polygons = shapely.polygons(xy[mesh.triangles])
    assert shapely.area(polygons).sum() == pytest.approx(shapely.union_all(polygons).area, rel=1e-9), "no overlaps"
    shape = rp.shape_report(mesh)
    assert shape["share_25"] >= 0.99 and shape["under_10"] == 0 and shape["median_angle"] >= 55
    assert rp.size_report(mesh, 0.25)["graded_pairs"] >= 0.99  # the springs: 0.985-0.990 with the levels alone
    if mode == "constant":
        assert abs(rp.size_report(mesh, 0.25)["median_edge"] / 60.0 - 1) < 0.1
    channels = rp.channel_report(mesh, nodes_mesh.boundary, 12.0)
    assert channels["share_across"] >= 0.97  # 0.95-0.96 with the levels alone
    fit = rp.fit_report(mesh, nodes_mesh.boundary)
    assert fit["fit_max_elements"] <= 0.5 and fit["area_outside"] < 0.01
    assert len(mesh.rings) == 2
    error = np.abs(mesh.nodes[:, 2] - linear_bed(xy))
    assert np.median(error) < 1e-6
    again = quality_mesh(nodes_mesh, options=options)
    assert np.array_equal(again.nodes, mesh.nodes) and np.array_equal(again.triangles, mesh.triangles)


@needs_cdt
def test_the_lattice_engine_follows_breaklines_and_is_cancelled_between_rounds(soundings):
    _, nodes_mesh = soundings
    line = np.array([[300.0, 300.0], [1700.0, 500.0]]) + ORIGIN
    mesh = quality_mesh(nodes_mesh, options=QualityOptions(element_size=60.0, engine="lattice"), breaklines=[line])
    edges = {tuple(sorted(e)) for t in mesh.triangles.tolist() for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    on = np.flatnonzero(shapely.dwithin(shapely.LineString(line), shapely.points(mesh.nodes[:, :2]), 1e-6))
    along = on[np.argsort(mesh.nodes[on, 0])]
    assert along.size > 10 and all(tuple(sorted(p)) in edges for p in zip(along[:-1], along[1:]))
    calls = []

    def cancel_in_the_mesher(fraction, message):
        calls.append(message)
        if message and message.startswith("lattice engine:"):
            raise Cancelled()

    with pytest.raises(Cancelled):
        quality_mesh(nodes_mesh, options=QualityOptions(element_size=60.0, engine="lattice"),
                     progress=Progress(cancel_in_the_mesher))


def test_smoothing_skips_only_the_nodes_no_round_can_move():
    # A lattice with a rough patch: the nodes far from it are their own ODT target, so leaving
    # them out changes nothing; the patch and the rings round it move as in a whole-mesh pass.
    from scipy.spatial import Delaunay

    from automesh.core.remesh import smoothing

    rows, cols = np.meshgrid(np.arange(40), np.arange(40), indexing="ij")
    xy = np.column_stack([(cols + 0.5 * (rows % 2)).ravel(), (rows * np.sqrt(3) / 2).ravel()]) * 10.0
    rough = np.flatnonzero(np.hypot(*(xy - [200.0, 170.0]).T) < 30.0)
    xy[rough] += np.random.default_rng(1).normal(0.0, 1.5, (rough.size, 2))
    triangles = Delaunay(xy).simplices.astype(np.int64)
    fixed = np.zeros(xy.shape[0], dtype=bool)
    fixed[np.flatnonzero((xy[:, 0] < 6) | (xy[:, 0] > 385) | (xy[:, 1] < 1) | (xy[:, 1] > 337))] = True
    sizes = np.full(xy.shape[0], 10.0)
    moved = smoothing.odt_smoothed(xy, triangles, sizes, fixed)
    origin = xy.mean(axis=0)
    h = sizes[triangles].mean(axis=1)
    whole = smoothing._odt_rounds(xy - origin, triangles, 1.0 / h ** 4, ~fixed, *smoothing.areas_and_min_angles(
        xy - origin, triangles), smoothing.ROUNDS) + origin
    assert np.abs(moved - whole).max() < 1e-9
    changed = np.flatnonzero(np.abs(moved - xy).max(axis=1) > 1e-9)
    assert changed.size > rough.size and np.isin(rough, changed).mean() > 0.9
    assert np.hypot(*(xy[changed] - [200.0, 170.0]).T).max() < 30.0 + 4 * 10.0, "only the patch and its rings"


@needs_cdt
def test_the_lattice_engines_settled_elements_are_those_of_the_whole_triangulation():
    # The lattice engine triangulates only the band at the shore and the seams, with the
    # settled elements' outline as a constraint: each settled element must be one the whole
    # constrained triangulation of every point would make too.
    from scipy.spatial import cKDTree

    from automesh.core.engine import constrained_delaunay
    from automesh.core.remesh import lattice
    from automesh.core.remesh.sizing import SizeField

    domain = shapely.Polygon([(0, 0), (2000, 0), (2000, 1500), (0, 1500)],
                             [[(700, 600), (1100, 600), (900, 900)]])
    corners = np.array([[-10.0, -10.0], [2010.0, -10.0], [2010.0, 1510.0], [-10.0, 1510.0]])
    size = SizeField(points=corners, triangles=np.array([[0, 1, 2], [0, 2, 3]]), values=np.array([20.0, 60.0, 60.0, 20.0]))
    rings = shapely.segmentize(domain, 20.0)
    fixed_xy, edges = lattice._constraints(rings, [])
    levels, boundary, front = lattice._lattice_points(rings, size, fixed_xy, edges, Progress())
    assert len(levels) > 3, "a graded size: several levels and their seams"
    assert front.shape[0] > 0, "and a front row on the shore"
    settled = lattice._settled_triangles(levels, boundary, 20.0) + fixed_xy.shape[0] + front.shape[0]
    points = np.vstack([fixed_xy, front, *[level.points for level in levels]])
    whole, _, _ = constrained_delaunay(points - points.mean(axis=0), edges, inside_rings=True)
    made = {tuple(sorted(t)) for t in whole.tolist()}
    assert settled.shape[0] > 0.5 * whole.shape[0]
    assert all(tuple(sorted(t)) in made for t in settled.tolist())
    # And a point that is not the lattice's, inside some lattice elements' circumcircles: those
    # are not settled, the others are.
    rows, cols = np.meshgrid(np.arange(12), np.arange(12), indexing="ij")
    rows, cols = rows.ravel(), cols.ravel()
    level = lattice.Level(10.0, np.column_stack([(cols + 0.5 * (rows % 2)) * 10.0, rows * 10.0 * np.sqrt(3) / 2]),
                          rows, cols, np.full(rows.size, 10.0))
    stray = level.points[65] + [3.0, 1.0]
    settled = lattice._settled_triangles([level], cKDTree(stray[None, :]), 10.0) + 1
    whole, _, _ = constrained_delaunay(np.vstack([stray, level.points]) - 50.0, np.zeros((0, 2), dtype=np.int64))
    made = {tuple(sorted(t)) for t in whole.tolist()}
    assert all(tuple(sorted(t)) in made for t in settled.tolist())
    assert 0.8 * whole.shape[0] < settled.shape[0] < whole.shape[0] - 3


def test_a_lattice_levels_nodes_are_exactly_those_whose_size_lies_in_its_band():
    # Found row by row in each background triangle, only over the part of it in the band: the
    # same nodes as every node of the lattice over the whole extent, filtered by the size there.
    from scipy.spatial import Delaunay

    from automesh.core.remesh import lattice
    from automesh.core.remesh.sizing import SizeField

    rng = np.random.default_rng(5)
    points = np.vstack([[[-50.0, -50.0], [2050.0, -50.0], [2050.0, 1550.0], [-50.0, 1550.0]],
                        rng.uniform([0, 0], [2000, 1500], (60, 2))])
    triangles = Delaunay(points).simplices
    size = SizeField(points=points, triangles=triangles, values=rng.uniform(10.0, 80.0, points.shape[0]))
    planes = lattice.Planes.of(size)
    spacing = 20.0
    rows, cols = np.meshgrid(np.arange(-5, 100), np.arange(-5, 110), indexing="ij")
    rows, cols = rows.ravel(), cols.ravel()
    xy = np.column_stack([(cols + 0.5 * (rows % 2)) * spacing, rows * spacing * np.sqrt(3) / 2])
    box = shapely.box(-50.0, -50.0, 2050.0, 1550.0)
    inside = shapely.contains_xy(box, xy[:, 0], xy[:, 1])
    at = np.full(rows.size, -1.0)
    at[inside] = size.at(xy[inside])
    for lower, upper in ((0.0, 23.0), (23.0, 26.45), (40.0, np.inf)):
        found, sizes, found_rows, found_cols = lattice._level_candidates(planes, spacing, lower, upper)
        wanted = inside & (at >= lower) & (at < upper)
        # A node on the band's edge or on the background's may fall either way by rounding.
        margin = (np.abs(at - lower) > 1e-6) & (np.abs(at - upper) > 1e-6)
        margin &= shapely.distance(box.exterior, shapely.points(xy)) > 1e-6
        got = set(zip(found_rows.tolist(), found_cols.tolist()))
        expected = set(zip(rows[wanted & margin].tolist(), cols[wanted & margin].tolist()))
        unclear = set(zip(rows[~margin].tolist(), cols[~margin].tolist()))
        assert expected and expected <= got and not (got - expected - unclear)
        assert np.allclose(sizes, size.at(found), rtol=1e-9)


def test_the_front_row_stands_an_equilateral_element_on_each_shore_segment():
    from scipy.spatial import cKDTree

    from automesh.core.remesh import lattice

    square = shapely.segmentize(shapely.box(0, 0, 400, 300), 20.0)
    fixed_xy, edges = lattice._constraints(square, [])
    rings = cKDTree(shapely.get_coordinates(shapely.segmentize(shapely.linestrings(fixed_xy[edges]), 5.0)))
    front = lattice._front_row(square, fixed_xy, edges, rings)
    # Every segment's but the two at each corner, whose apexes stand half a segment from the
    # other side: nearer another shore than FRONT_CLEARANCE.
    assert front.shape[0] == edges.shape[0] - 8
    assert shapely.contains_xy(square, front[:, 0], front[:, 1]).all()
    distance = shapely.distance(square.exterior, shapely.points(front))
    assert np.allclose(distance, 20.0 * np.sqrt(3) / 2)
    # A water body two segments wide: the apexes of one shore would stand on the other's, so none.
    slot = shapely.segmentize(shapely.box(0, 0, 400, 40), 20.0)
    fixed_xy, edges = lattice._constraints(slot, [])
    rings = cKDTree(shapely.get_coordinates(shapely.segmentize(shapely.linestrings(fixed_xy[edges]), 5.0)))
    front = lattice._front_row(slot, fixed_xy, edges, rings)
    assert (shapely.distance(slot.exterior, shapely.points(front)) > 0.7 * 20.0 - 1e-9).all()
    # A sharp corner of the water: its two apexes become one.
    wedge = shapely.segmentize(shapely.Polygon([(0, 0), (400, 0), (400, 60)]), 20.0)
    fixed_xy, edges = lattice._constraints(wedge, [])
    rings = cKDTree(shapely.get_coordinates(shapely.segmentize(shapely.linestrings(fixed_xy[edges]), 1.0)))
    front = lattice._front_row(wedge, fixed_xy, edges, rings)
    gaps = cKDTree(front).query(front, k=2)[0][:, 1]
    assert gaps.min() >= 0.5 * 20.0 * 0.999


def test_the_springs_spread_nodes_to_the_size_without_folding_an_element():
    # Random nodes in a square whose size grows fourfold from west to east: after the springs,
    # the edges follow the size (their length over the size at their middle varies half as much
    # or less), the fixed nodes stay, and no element folds.
    from automesh.core.engine import constrained_delaunay
    from automesh.core.remesh import lattice

    rng = np.random.default_rng(2)
    ring = shapely.get_coordinates(shapely.segmentize(shapely.box(0, 0, 1000, 1000), 25.0).exterior)[:-1]
    inner = rng.uniform(40, 960, (6000, 2))
    # At random, at about the density the size asks (1 / size^2): random spacings, the right count.
    inner = inner[rng.random(inner.shape[0]) < (20.0 / (20.0 + 60.0 * inner[:, 0] / 1000.0)) ** 2]
    xy = np.vstack([ring, inner]) - 500.0
    k = ring.shape[0]
    edges = np.column_stack([np.arange(k), (np.arange(k) + 1) % k])
    fixed = np.zeros(xy.shape[0], dtype=bool)
    fixed[:k] = True

    def size_at(p):
        return 20.0 + 60.0 * (p[:, 0] + 500.0) / 1000.0

    def spread(points, triangles):
        pairs = np.unique(np.sort(np.vstack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1),
                          axis=0)
        length = np.hypot(*(points[pairs[:, 0]] - points[pairs[:, 1]]).T)
        ratio = length / size_at(0.5 * (points[pairs[:, 0]] + points[pairs[:, 1]]))
        return ratio.std() / ratio.mean()

    triangles, _, points = constrained_delaunay(xy, edges, inside_rings=True)
    before = spread(points, triangles)
    for _ in range(6):
        moved = lattice._relaxed(points, triangles, size_at(points), fixed)
        assert (signed_areas(moved, triangles) > 0).all()
        assert np.array_equal(moved[fixed], points[fixed])
        triangles, _, points = constrained_delaunay(moved, edges, inside_rings=True)
    assert spread(points, triangles) < 0.5 * before
