"""Rasters read and meshed by windows (core.windows), and the pieces run on workers (core.tasks)."""

import importlib.util
import os
import time
from pathlib import Path

import numpy as np
import pytest
import shapely

from automesh.core.contour import contour_water, level_water, water_bodies
from automesh.core.mesh import SHORE
from automesh.core.progress import Cancelled, Progress
from automesh.core.raster import Grid, raster_mesh
from automesh.core.remesh import QualityOptions
from automesh.core.tasks import Cluster, Runner, dask_version
from automesh.core.topology import signed_areas
from automesh.core.windows import (
    RasterFile,
    WaterJob,
    joined_water,
    window_water,
    windowed_raster_mesh,
    windows,
    without_straight_vertices,
)

from ..conftest import needs_dask, needs_gmsh

BENCH = Path(__file__).resolve().parents[2] / "bench" / "synthetic_dem.py"


def synthetic_dem(folder: Path, rows: int, cols: int, tile: int, cell: float, hole: bool = False) -> RasterFile:
    spec = importlib.util.spec_from_file_location("synthetic_dem", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return RasterFile.open(str(module.build(folder, rows, cols, tile, cell, hole=hole)))


@pytest.fixture(scope="module")
def coast(tmp_path_factory):
    """A 10 km x 6 km coast of 40 m cells in a VRT of six tiles: islands, an estuary, a shelf."""
    return synthetic_dem(tmp_path_factory.mktemp("coast"), 150, 250, 100, 40.0)


@pytest.fixture(scope="module")
def coast_with_a_hole(tmp_path_factory):
    return synthetic_dem(tmp_path_factory.mktemp("hole"), 150, 250, 100, 40.0, hole=True)


def whole_grid(raster: RasterFile) -> Grid:
    return Grid(values=raster.read(0, 0, raster.rows, raster.cols), x0=raster.x0, y0=raster.y0, dx=raster.dx,
                dy=raster.dy, crs=raster.crs)


def windowed_water(raster: RasterFile, size: int):
    found = [window_water(w, WaterJob(raster, 0.0, False, 3)) for w in windows(raster.rows, raster.cols, size)]
    return joined_water([shapely.from_wkb(f["polygon"]) for f in found]), found


@pytest.mark.parametrize("rows, cols, size", [(150, 250, 64), (7, 9, 4), (10, 10, 8), (3, 200, 50)])
def test_windows_share_out_every_square_and_every_centre_once(rows, cols, size):
    cut = windows(rows, cols, size)
    squares = sum((w.rows[1] - w.rows[0]) * (w.cols[1] - w.cols[0]) for w in cut)
    assert squares == (rows - 1) * (cols - 1)
    owned = np.zeros((rows, cols), dtype=int)
    for window in cut:
        owned[window.owned()] += 1
        assert window.rows[1] - window.rows[0] <= size and window.cols[1] - window.cols[0] <= size
    assert (owned == 1).all()


@pytest.mark.parametrize("size", [32, 97, 249])
def test_the_windows_contour_is_the_whole_rasters_to_the_last_bit(coast, size):
    grid = whole_grid(coast)
    whole = contour_water(grid.values, grid.values, 0.0, coast.x0, coast.y0, coast.dx, coast.dy)
    water, found = windowed_water(coast, size)
    kept, lost, filled, _ = water_bodies(water, coast.extent, coast.dx * coast.dy)
    assert shapely.equals_exact(shapely.normalize(kept), without_straight_vertices(whole.polygon), 0.0)
    assert sum(f["wet"] for f in found) == int((grid.values < 0).sum())
    assert min(f["low"] for f in found) == np.nanmin(grid.values)


def test_cells_without_data_are_dry_and_the_seams_still_close(coast_with_a_hole):
    grid = whole_grid(coast_with_a_hole)
    assert np.isnan(grid.values).sum() > 100
    whole = level_water(grid.values, 0.0, grid.x0, grid.y0, grid.dx, grid.dy)
    water, _ = windowed_water(coast_with_a_hole, 40)
    assert shapely.is_valid(water)
    holes = sum(len(p.interiors) for p in shapely.get_parts(water))
    assert holes == sum(len(p.interiors) for p in shapely.get_parts(whole))  # the hole is an island, not a sliver
    # Only round the hole do the rules differ (its cells' dry values), by less than a cell's width along it.
    assert shapely.symmetric_difference(water, whole).area < 0.5 * grid.dx * shapely.length(whole)
    missing = shapely.points(grid.centres(*np.nonzero(np.isnan(grid.values))))
    assert not shapely.contains(water, missing).any()


@needs_gmsh
def test_a_raster_meshed_by_windows_is_the_raster_meshed_whole(coast):
    options = QualityOptions(element_size=150.0, engine="gmsh")
    whole = raster_mesh(whole_grid(coast), z_is_depth=False, quality=options, min_area_cells=30)
    windowed = windowed_raster_mesh(coast, quality=options, z_is_depth=False, min_area_cells=30, window_cells=48)
    assert windowed.triangles.shape[0] == pytest.approx(whole.triangles.shape[0], rel=0.01)
    assert windowed.boundary.symmetric_difference(whole.boundary).area < 1e-6 * whole.boundary.area
    xy = windowed.nodes[:, :2]
    assert np.unique(xy, axis=0).shape[0] == xy.shape[0]
    assert (signed_areas(xy - xy.mean(axis=0), windowed.triangles) > 0).all()
    # The depths: the same bilinear surface, read by windows; on the islands meshed over, the water's.
    surface = whole_grid(coast)
    expected = surface.sample(xy, np.isfinite(surface.values))
    shore = windowed.depth_source == SHORE
    grid = whole_grid(coast)
    filled = water_bodies(level_water(grid.values, 0.0, grid.x0, grid.y0, grid.dx, grid.dy), coast.extent,
                          coast.dx * coast.dy, 30, 30)[2]
    assert filled
    on_island = shapely.contains_xy(shapely.union_all(filled), xy[:, 0], xy[:, 1])
    plain = ~shore & ~on_island
    assert np.abs(windowed.nodes[plain, 2] - expected[plain]).max() < 1e-9
    assert (windowed.nodes[shore, 2] == 0.0).all() and shore.sum() > 100
    assert (windowed.nodes[on_island, 2] < 0.0).all() and on_island.any()
    # The water bodies left out: the same cells, with their values.
    assert np.array_equal(np.sort(windowed.dropped_rows), np.sort(whole.dropped_rows)) and whole.dropped_rows.size
    assert np.allclose(windowed.dropped_xyz[:, 2], surface.values.ravel()[windowed.dropped_rows])


def test_only_the_quality_mesh_is_made_by_windows(coast):
    with pytest.raises(ValueError, match="NODES=1"):
        windowed_raster_mesh(coast, quality=None)


def test_a_raster_without_data_says_so(tmp_path):
    from osgeo import gdal

    path = str(tmp_path / "empty.tif")
    dataset = gdal.GetDriverByName("GTiff").Create(path, 40, 30, 1, gdal.GDT_Float32)
    dataset.SetGeoTransform((500000.0, 10.0, 0.0, 4500000.0, 0.0, -10.0))
    band = dataset.GetRasterBand(1)
    band.SetNoDataValue(-9999.0)
    band.Fill(-9999.0)
    dataset = band = None
    with pytest.raises(ValueError, match="the raster has no data"):
        windowed_raster_mesh(RasterFile.open(path, crs="EPSG:32618"), quality=QualityOptions(element_size=50.0),
                             window_cells=16)


def square(x, shared=None):
    return x * x + (shared or 0), os.getpid()


def failing(x):
    if x == 3:
        raise ValueError("the third piece has no water; check SHORELINE_LEVEL")
    return x


def sleepy(x):
    time.sleep(0.5)
    return x


@pytest.mark.parametrize("cluster", [None, Cluster(workers=2, dask=False),
                                     pytest.param(Cluster(workers=2), marks=needs_dask)],
                         ids=["here", "processes", "dask"])
def test_pieces_come_back_in_order_whatever_ran_them(cluster):
    with Runner(cluster) as runner:
        out = runner.map(square, list(range(12)), shared=5)
        assert [value for value, _ in out] == [k * k + 5 for k in range(12)]
        if cluster is not None:
            assert len({pid for _, pid in out} - {os.getpid()}) >= 1
        with pytest.raises(ValueError, match="third piece"):
            runner.map(failing, list(range(6)))


@needs_dask
def test_a_cancel_stops_the_pieces_at_once():
    asked = time.perf_counter()
    with Runner(Cluster(workers=2)) as runner:
        runner.map(square, [1, 2])  # started
        asked = time.perf_counter()
        with pytest.raises(Cancelled):
            runner.map(sleepy, list(range(40)), Progress(is_cancelled=lambda: time.perf_counter() - asked > 0.6))
        assert time.perf_counter() - asked < 6.0  # not the 10 s the pieces would take


def test_the_cluster_comes_from_the_setting_or_the_environment(monkeypatch):
    from automesh.core.tasks import cluster_from_environment

    monkeypatch.setenv("AUTOMESH_WORKERS", "3")
    monkeypatch.setenv("AUTOMESH_DASK", "0")
    monkeypatch.delenv("AUTOMESH_DASK_SCHEDULER", raising=False)
    cluster = cluster_from_environment("")
    assert cluster == Cluster(address=None, workers=3, dask=False) and cluster.local_workers == 3
    monkeypatch.setenv("AUTOMESH_WORKERS", "many")
    with pytest.raises(ValueError, match="AUTOMESH_WORKERS must be a whole number"):
        cluster_from_environment("")


def test_a_remote_cluster_gets_the_plugin_under_the_name_its_pieces_are_pickled_with(tmp_path):
    import zipfile

    from automesh.core import tasks

    names = zipfile.ZipFile(tasks._package_zip(str(tmp_path))).namelist()
    top = tasks.__name__.split(".")[0]
    assert f"{top}/core/windows.py" in names and f"{top}/core/remesh/gmsh_worker.py" in names
    assert f"{top}/__init__.py" in names and not any("/tests/" in n for n in names)


@pytest.fixture()
def scheduler(tmp_path):
    """A Dask scheduler and one worker of their own processes, as on a user's machines."""
    import shutil
    import socket
    import subprocess
    import sys

    dask = shutil.which("dask", path=os.path.dirname(sys.executable))
    if dask is None:
        pytest.skip("the dask command is not installed beside this Python")
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    started = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                 "--dashboard-address", ":0"], cwd=tmp_path, stderr=subprocess.DEVNULL)]
    started.append(subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--nworkers", "2",
                                     "--dashboard-address", ":0"], cwd=tmp_path, stderr=subprocess.DEVNULL))
    yield address
    for process in reversed(started):
        process.terminate()
        process.wait(timeout=30)


@needs_dask
@needs_gmsh
def test_a_users_scheduler_runs_the_pieces_and_makes_the_same_mesh(scheduler, coast):
    options = QualityOptions(element_size=150.0, engine="gmsh")
    here = windowed_raster_mesh(coast, quality=options, z_is_depth=False, window_cells=48)
    messages = []
    remote = windowed_raster_mesh(coast, quality=options, z_is_depth=False, window_cells=48,
                                  cluster=Cluster(address=scheduler), progress=Progress(lambda f, m: messages.append(m)))
    assert np.array_equal(here.nodes, remote.nodes) and np.array_equal(here.triangles, remote.triangles)
    assert any(m and f"the Dask cluster at {scheduler}" in m for m in messages)


def test_an_unreachable_scheduler_says_so(monkeypatch):
    from automesh.core import tasks

    monkeypatch.setattr(tasks, "CONNECT_SECONDS", 2)
    if dask_version() is None:
        with pytest.raises(ValueError, match="dask.distributed is not installed"):
            Cluster(address="tcp://127.0.0.1:9")
        return
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        with Runner(Cluster(address="tcp://127.0.0.1:9")) as runner:
            runner.map(square, [1, 2])
