"""Rasters larger than memory, meshed by windows: each piece reads only its own window of cells
(GDAL: a GeoTIFF, a COG, a VRT mosaic of tiles) on whichever worker runs it (:mod:`.tasks`).

The raster's cell squares (four neighbouring centres each) are shared out among windows of
WINDOW_CELLS squares a side; neighbouring windows share the row or column of centres on their
seam. A window's contour (:func:`.contour.level_water`) is cut along its seams, at those centres:
marching squares on a square depends on its four corners only, and the coordinates are computed
from the whole raster's cell indices, so both sides of a seam hold the very same vertices and
the windows' water joins into one polygon exactly (a coverage union). Cells without data take a
dry value from their eight neighbours (not from the nearest cell with data, which may lie in
another window), so a window's contour never depends on cells it does not read.

Then the water's bodies and islands are judged whole (:func:`.contour.water_bodies`), the
quality mesh is made (its strips as pieces too), and each node's depth is read from the window it
lies in. GDAL's Python bindings (``osgeo``, beside every QGIS) read the cells; the adapter only
says which file and band.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import shapely

from .contour import KEPT_REASON, level_water, off_the_level, water_bodies
from .progress import Progress, as_progress
from .raster import (
    CONTOUR_TOLERANCE,
    NO_DATA,
    _in_target,
    _Surface,
    check_level,
    raster_frame,
    sample_step,
    surface_bed,
)
from .tasks import Runner

WINDOW_CELLS = 2048  # squares a side: about 40 MB of float64 cells per window, 0.4 GB at a window's peak
WORKER_GDAL_CACHE = 128 * 2**20  # bytes of GDAL's block cache in a worker process
DEPTH_MARGIN = 8  # cells read round a window's nodes for their depths (and the nearest cell with data)


@dataclass(frozen=True)
class RasterFile:
    """A north-up band of a raster file GDAL opens, read by windows. Cell ``(r, c)`` spans x from
    ``x0 + c * dx`` to ``x0 + (c + 1) * dx`` and y from ``y0 - r * dy`` to ``y0 - (r + 1) * dy``;
    ``nodata``: the band's nodata value (None: none); ``crs``: authority id or WKT."""

    path: str
    band: int
    rows: int
    cols: int
    x0: float
    y0: float
    dx: float
    dy: float
    nodata: Optional[float] = None
    crs: Optional[str] = None

    @classmethod
    def open(cls, path: str, band: int = 1, crs: Optional[str] = None) -> RasterFile:
        """The :class:`RasterFile` of ``band`` of ``path``; a ``ValueError`` with the fix where
        GDAL cannot read it or it is rotated."""
        dataset = _dataset(path)
        if not 1 <= band <= dataset.RasterCount:
            raise ValueError(f"BAND {band} does not exist; the raster has {dataset.RasterCount} band(s)")
        x0, dx, rx, y0, ry, dy = dataset.GetGeoTransform()
        if rx or ry or dy >= 0:
            raise ValueError("the raster is rotated or south-up; warp it north-up first ('Warp (reproject)')")
        nodata = dataset.GetRasterBand(band).GetNoDataValue()
        if crs is None:
            reference = dataset.GetSpatialRef()
            if reference is not None:
                code = reference.GetAuthorityCode(None)
                crs = f"{reference.GetAuthorityName(None)}:{code}" if code else reference.ExportToWkt()
        return cls(path=path, band=band, rows=dataset.RasterYSize, cols=dataset.RasterXSize, x0=x0, y0=y0, dx=dx,
                   dy=-dy, nodata=nodata, crs=crs)

    @property
    def shape(self) -> Tuple[int, int]:
        return self.rows, self.cols

    @property
    def cells(self) -> int:
        return self.rows * self.cols

    @property
    def extent(self) -> Tuple[float, float, float, float]:
        return (self.x0, self.y0 - self.rows * self.dy, self.x0 + self.cols * self.dx, self.y0)

    def read(self, row: int, col: int, rows: int, cols: int) -> np.ndarray:
        """``(rows, cols) float64``: the cells from ``(row, col)``, NaN where there is no data."""
        from osgeo import gdal

        dataset = _dataset(self.path)  # held while its band is read: a band outliving it crashes GDAL
        band = dataset.GetRasterBand(self.band)
        values = band.ReadAsArray(col, row, cols, rows).astype(np.float64)
        if self.nodata is not None:
            values[values == self.nodata] = np.nan
        flags = band.GetMaskFlags()
        if not flags & gdal.GMF_ALL_VALID and not flags & gdal.GMF_NODATA:
            values[band.GetMaskBand().ReadAsArray(col, row, cols, rows) == 0] = np.nan
        values[~np.isfinite(values)] = np.nan
        del band, dataset
        return values


_DATASETS: Dict[str, object] = {}


def _dataset(path: str):
    """The GDAL dataset of ``path``: opened once per worker process and kept; opened afresh in
    the host's process (QGIS), which must hold no GDAL object past its own exit."""
    if path in _DATASETS:
        return _DATASETS[path]
    import multiprocessing

    from osgeo import gdal

    worker = multiprocessing.parent_process() is not None
    if worker:
        # GDAL's block cache (5% of the machine's memory by default, per process) would hold
        # more than the window; QGIS's own process keeps its setting.
        gdal.SetCacheMax(WORKER_GDAL_CACHE)
    try:
        dataset = gdal.Open(path)
    except RuntimeError as error:  # where the host turned GDAL's exceptions on
        dataset, reason = None, str(error)
    else:
        reason = gdal.GetLastErrorMsg() or "not a raster GDAL reads"
    if dataset is None:
        raise ValueError(f"GDAL cannot read the raster {path!r} ({reason}); check the path (a remote Dask "
                         "cluster's workers need it too: a shared folder or a /vsicurl/ URL)")
    if worker:
        _DATASETS[path] = dataset
    return dataset


@dataclass(frozen=True)
class Window:
    """The cell squares between centres ``rows[0]..rows[1]`` and ``cols[0]..cols[1]`` (inclusive)
    of a raster; ``last_row``/``last_col``: whether it reaches the raster's last row/column."""

    rows: Tuple[int, int]
    cols: Tuple[int, int]
    last_row: bool
    last_col: bool

    def owned(self) -> Tuple[slice, slice]:
        """The centres this window counts (a seam's row or column belongs to the window after it)."""
        return (slice(self.rows[0], self.rows[1] + (1 if self.last_row else 0)),
                slice(self.cols[0], self.cols[1] + (1 if self.last_col else 0)))


def windows(rows: int, cols: int, size: int = WINDOW_CELLS) -> List[Window]:
    """The windows of a ``rows x cols`` raster, row by row (see the module's docstring)."""
    row_seams = list(range(0, rows - 1, size)) + [rows - 1]
    col_seams = list(range(0, cols - 1, size)) + [cols - 1]
    out = []
    for i, (r0, r1) in enumerate(zip(row_seams[:-1], row_seams[1:])):
        for j, (c0, c1) in enumerate(zip(col_seams[:-1], col_seams[1:])):
            out.append(Window((r0, r1), (c0, c1), i == len(row_seams) - 2, j == len(col_seams) - 2))
    return out


def _dry_filled(values: np.ndarray, level: float) -> np.ndarray:
    """``values`` (elevations) with each NaN cell given a dry value: the level plus the largest
    distance from it of the cell's eight neighbours with data (plus a hair), or a metre above
    it; so the contour runs about half-way between the data and the cell."""
    missing = ~np.isfinite(values)
    if not missing.any():
        return values
    depth = np.where(missing, 0.0, np.abs(values - level))
    padded = np.pad(depth, 1)
    rows, cols = values.shape
    reach = np.zeros_like(values)
    for dr in (0, 1, 2):
        for dc in (0, 1, 2):
            np.maximum(reach, padded[dr:dr + rows, dc:dc + cols], out=reach)
    out = values.copy()
    out[missing] = level + np.where(reach[missing] > 0, reach[missing] + 1e-6, 1.0)
    return out


@dataclass(frozen=True)
class WaterJob:
    """What every window's water task shares."""

    raster: RasterFile
    level: float
    z_is_depth: bool
    step: int  # every step-th row and column's wet centres are size samples (rows % step == step // 2)


def window_water(window: Window, job: WaterJob) -> dict:
    """The water of one window: ``polygon`` (WKB, cut along the window's seams), ``wet``,
    ``finite``, ``low``, ``high`` (over the centres it owns) and ``samples (k, 3)``: x, y and the
    raster's value at the owned wet centres of the sample lattice."""
    raster = job.raster
    (r0, r1), (c0, c1) = window.rows, window.cols
    top, left = max(r0 - 1, 0), max(c0 - 1, 0)
    read = raster.read(top, left, min(r1 + 2, raster.rows) - top, min(c1 + 2, raster.cols) - left)
    elevation = -read if job.z_is_depth else read
    filled = off_the_level(_dry_filled(elevation, job.level), job.level)[r0 - top:r1 - top + 1, c0 - left:c1 - left + 1]
    own_rows, own_cols = window.owned()
    own = elevation[own_rows.start - top:own_rows.stop - top, own_cols.start - left:own_cols.stop - left]
    wet = np.isfinite(own) & (own < job.level)
    water = level_water(filled, job.level, raster.x0, raster.y0, raster.dx, raster.dy, first_row=r0, first_col=c0)
    x_low = raster.x0 if c0 == 0 else raster.x0 + (c0 + 0.5) * raster.dx
    x_high = raster.x0 + raster.cols * raster.dx if window.last_col else raster.x0 + (c1 + 0.5) * raster.dx
    y_high = raster.y0 if r0 == 0 else raster.y0 - (r0 + 0.5) * raster.dy
    y_low = raster.y0 - raster.rows * raster.dy if window.last_row else raster.y0 - (r1 + 0.5) * raster.dy
    if not water.is_empty:
        water = shapely.intersection(water, shapely.box(x_low, y_low, x_high, y_high))
    first_r = (job.step // 2 - own_rows.start) % job.step  # the sample lattice: rows % step == step // 2
    first_c = (job.step // 2 - own_cols.start) % job.step
    r, c = np.nonzero(wet[first_r::job.step, first_c::job.step])
    r, c = r * job.step + first_r + own_rows.start, c * job.step + first_c + own_cols.start
    finite = np.isfinite(own)
    return dict(polygon=shapely.to_wkb(water), wet=int(wet.sum()), finite=int(finite.sum()),
                low=float(own[finite].min()) if finite.any() else math.inf,
                high=float(own[finite].max()) if finite.any() else -math.inf,
                samples=np.column_stack([raster.x0 + (c + 0.5) * raster.dx, raster.y0 - (r + 0.5) * raster.dy,
                                         read[r - top, c - left]]))


def joined_water(pieces: Sequence) -> object:
    """The windows' water polygons as one (Multi)Polygon: their coverage union, checked, or a
    plain union where rounding left the coverage imperfect."""
    parts = [p for p in pieces if not p.is_empty]
    if not parts:
        return shapely.Polygon()
    polygons = np.array([q for p in parts for q in shapely.get_parts(p) if q.geom_type == "Polygon"], dtype=object)
    try:
        union = shapely.coverage_union_all(polygons)
        if not shapely.is_valid(union):
            union = shapely.union_all(polygons)
    except shapely.errors.GEOSException:
        union = shapely.union_all(polygons)
    return without_straight_vertices(union)


def without_straight_vertices(polygon):
    """``polygon`` without the ring vertices that lie on an axis-parallel line with both their
    neighbours: where the seams end on the raster's edge, so that the windows' water is the very
    polygon the whole raster's contour is."""
    def kept(ring) -> np.ndarray:
        xy = np.asarray(ring.coords)[:-1]
        before, after = np.roll(xy, 1, axis=0), np.roll(xy, -1, axis=0)
        straight = (((before[:, 0] == xy[:, 0]) & (xy[:, 0] == after[:, 0]))
                    | ((before[:, 1] == xy[:, 1]) & (xy[:, 1] == after[:, 1])))
        return xy[~straight] if (~straight).sum() >= 3 else xy

    parts = [shapely.Polygon(kept(part.exterior), [kept(ring) for ring in part.interiors])
             for part in shapely.get_parts(polygon)]
    return shapely.normalize(shapely.multipolygons(parts) if len(parts) > 1 else parts[0])


@dataclass(frozen=True)
class DepthJob:
    raster: RasterFile
    level: float
    z_is_depth: bool


def window_depths(item: tuple, job: DepthJob) -> np.ndarray:
    """``(q,)``: the raster's values at ``points (q, 2)`` (its CRS), bilinear between the centres
    with data (``in_island (q,)``: on the wet cells only, for the islands meshed over, whose
    land takes the water's depth), or the nearest such cell's within DEPTH_MARGIN; NaN beyond.
    ``item``: ``(points, in_island)``."""
    from .raster import Grid

    points, in_island = item
    raster = job.raster
    fc = (points[:, 0] - raster.x0) / raster.dx - 0.5
    fr = (raster.y0 - points[:, 1]) / raster.dy - 0.5
    top = int(max(math.floor(fr.min()) - DEPTH_MARGIN, 0))
    left = int(max(math.floor(fc.min()) - DEPTH_MARGIN, 0))
    bottom = int(min(math.floor(fr.max()) + DEPTH_MARGIN + 2, raster.rows))
    right = int(min(math.floor(fc.max()) + DEPTH_MARGIN + 2, raster.cols))
    values = raster.read(top, left, bottom - top, right - left)
    grid = Grid(values=values, x0=raster.x0 + left * raster.dx, y0=raster.y0 - top * raster.dy, dx=raster.dx,
                dy=raster.dy)
    valid = np.isfinite(values)
    out = np.full(points.shape[0], np.nan)
    if valid.any():
        plain = ~in_island
        out[plain] = grid.sample(points[plain], valid)
        if in_island.any():
            elevation = -values if job.z_is_depth else values
            wet = valid & (elevation < job.level)
            out[in_island] = grid.sample(points[in_island], wet) if wet.any() else grid.sample(points[in_island], valid)
    return out


def window_dropped(item: tuple, job: DepthJob) -> Tuple[np.ndarray, np.ndarray]:
    """``(flat (k,), values (k,))``: the wet cells of one window (``item``: ``(window, lost)``,
    ``lost`` the WKB of the water bodies left out that reach it) whose centres lie in them."""
    window, lost = item
    raster = job.raster
    rows, cols = window.owned()
    values = raster.read(rows.start, cols.start, rows.stop - rows.start, cols.stop - cols.start)
    elevation = -values if job.z_is_depth else values
    r, c = np.nonzero(np.isfinite(elevation) & (elevation < job.level))
    x = raster.x0 + (c + cols.start + 0.5) * raster.dx
    y = raster.y0 - (r + rows.start + 0.5) * raster.dy
    bodies = shapely.from_wkb(lost)
    shapely.prepare(bodies)
    inside = shapely.contains_xy(bodies, x, y)
    return (r[inside] + rows.start) * raster.cols + c[inside] + cols.start, values[r[inside], c[inside]]


def windowed_raster_mesh(raster: RasterFile, *, quality, shoreline_level: float = 0.0, z_is_depth: bool = True,
                         min_area_cells: int = 4, min_island_cells: Optional[int] = None, keep: str = "all",
                         target_crs: Optional[str] = None, material=1, numbering: str = "bandwidth",
                         cluster=None, progress: Optional[Progress] = None,
                         breaklines: Optional[Sequence[np.ndarray]] = None, window_cells: int = WINDOW_CELLS):
    """The quality mesh of the water of ``raster`` below ``shoreline_level``, bounded by the
    level's contour, as :func:`.raster.raster_mesh` makes it (``shore`` "contour", ``quality``
    a ``QualityOptions``), read and meshed by windows on ``cluster`` (a :class:`.tasks.Cluster`;
    None: here): no process holds more than a window of cells."""
    from .remesh import bed_mesh

    progress = as_progress(progress)
    if quality is None:
        raise ValueError(f"a raster of {raster.cells / 1e6:,.0f} million cells is meshed by windows with the quality "
                         "mesh only (NODES=1, ELEMENT_SIZE in metres): a node on every wet cell would be "
                         f"{raster.cells / 1e6:,.0f} million nodes; or clip the raster, or resample it to larger cells")
    min_island_cells, target, forward, backward, cell = raster_frame(raster, target_crs, min_area_cells,
                                                                     min_island_cells)
    # The wet cells are not counted before the windows are read: the sample lattice is chosen
    # for all the raster's cells, so that it never holds more than MAX_BACKGROUND_SAMPLES.
    step = sample_step(raster.cells, quality.element_size, 1, cell)
    cut = windows(raster.rows, raster.cols, window_cells)
    with Runner(cluster) as runner:
        progress.report(0.0, f"{raster.rows:,} x {raster.cols:,} cells read in {len(cut)} windows of at most "
                             f"{window_cells} x {window_cells} on {runner.description if len(cut) > 1 else 'this process'}")
        found = runner.map(window_water, cut, progress.step(0.0, 0.12),
                           shared=WaterJob(raster, shoreline_level, z_is_depth, step))
        if not any(f["finite"] for f in found):
            raise ValueError(NO_DATA)
        check_level(min(f["low"] for f in found), max(f["high"] for f in found), shoreline_level)
        wet_count = sum(f["wet"] for f in found)
        water = joined_water([shapely.from_wkb(f["polygon"]) for f in found])
        polygon, lost, filled, notes = water_bodies(water, raster.extent, raster.dx * raster.dy, min_area_cells,
                                                    min_island_cells, keep, area_scale=cell * cell /
                                                    (raster.dx * raster.dy))
        progress.report(0.13, f"the {shoreline_level:g} contour: {wet_count:,} of {raster.cells:,} cell centres in "
                              "the water")
        for note in notes:
            progress.report(0.13, note)
        polygon = shapely.simplify(polygon, CONTOUR_TOLERANCE * max(raster.dx, raster.dy), preserve_topology=True)
        samples = np.concatenate([f["samples"] for f in found])
        del found
        shapely.prepare(polygon)
        samples = samples[shapely.contains_xy(polygon, samples[:, 0], samples[:, 1])]
        dropped_rows, dropped_values = _dropped_cells(runner, raster, lost, shoreline_level, z_is_depth, cut,
                                                      progress.step(0.13, 0.14))
        polygon_target = _in_target(raster, polygon, target)
        level_value = -shoreline_level if z_is_depth else shoreline_level
        islands = shapely.union_all(filled) if filled else None
        job = DepthJob(raster, shoreline_level, z_is_depth)

        def sample(xy: np.ndarray) -> np.ndarray:
            return _windowed_sample(runner, job, xy, islands, samples, window_cells, progress.step(0.95, 0.97))

        surface = _Surface(sample, raster.extent, (raster.dx, raster.dy), level_value, forward, backward)
        bed = surface_bed(forward(samples[:, :2]), samples[:, 2], step * cell, max(wet_count, 3), surface, z_is_depth)
        mesh = bed_mesh(bed, polygon_target, quality, crs=target, z_is_depth=z_is_depth, material=material,
                        numbering=numbering, progress=progress.step(0.15, 0.98), breaklines=breaklines,
                        shore=surface.shore_of(polygon_target), runner=runner)
    dr, dc = np.divmod(dropped_rows, raster.cols)
    dropped_xyz = (np.column_stack([forward(np.column_stack([raster.x0 + (dc + 0.5) * raster.dx,
                                                              raster.y0 - (dr + 0.5) * raster.dy])), dropped_values])
                   if dropped_rows.size else np.zeros((0, 3)))
    return replace(mesh, crs=target, z_is_depth=z_is_depth, dropped_rows=dropped_rows, dropped_xyz=dropped_xyz,
                   dropped_reasons=(KEPT_REASON[keep],) * dropped_rows.size, boundary=polygon_target)


def _dropped_cells(runner: Runner, raster: RasterFile, lost: List, level: float, z_is_depth: bool,
                   cut: List[Window], progress: Progress) -> Tuple[np.ndarray, np.ndarray]:
    """The flat indices and values of the wet cells of the water bodies ``lost``, found by the
    windows those reach."""
    if not lost:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    tree = shapely.STRtree(lost)
    items = []
    for window in cut:
        rows, cols = window.owned()
        box = shapely.box(raster.x0 + cols.start * raster.dx, raster.y0 - rows.stop * raster.dy,
                          raster.x0 + cols.stop * raster.dx, raster.y0 - rows.start * raster.dy)
        hits = tree.query(box, predicate="intersects")
        if hits.size:
            items.append((window, shapely.to_wkb(shapely.union_all([lost[k] for k in hits]))))
    found = runner.map(window_dropped, items, progress, shared=DepthJob(raster, level, z_is_depth))
    if not found:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    flat = np.concatenate([f for f, _ in found])
    values = np.concatenate([v for _, v in found])
    order = np.argsort(flat, kind="stable")
    return flat[order].astype(np.int64), values[order]


def _windowed_sample(runner: Runner, job: DepthJob, xy: np.ndarray, islands, samples: np.ndarray, window_cells: int,
                     progress: Progress) -> np.ndarray:
    """``(q,)``: the raster's values at ``xy (q, 2)`` (its CRS), each read by the window it lies
    in (:func:`window_depths`); where none has data near, the nearest size sample's value."""
    raster = job.raster
    col = np.clip(((xy[:, 0] - raster.x0) / raster.dx).astype(np.int64), 0, raster.cols - 1) // window_cells
    row = np.clip(((raster.y0 - xy[:, 1]) / raster.dy).astype(np.int64), 0, raster.rows - 1) // window_cells
    key = row * (raster.cols // window_cells + 1) + col
    order = np.argsort(key, kind="stable")
    starts = np.flatnonzero(np.diff(key[order], prepend=-1))
    groups = np.split(order, starts[1:])
    in_island = np.zeros(xy.shape[0], dtype=bool)
    if islands is not None:
        shapely.prepare(islands)
        in_island = shapely.contains_xy(islands, xy[:, 0], xy[:, 1])
    found = runner.map(window_depths, [(xy[g], in_island[g]) for g in groups], progress,
                       shared=job, weights=[g.size for g in groups])
    out = np.empty(xy.shape[0])
    for group, values in zip(groups, found):
        out[group] = values
    missing = ~np.isfinite(out)
    if missing.any() and samples.shape[0]:
        from scipy.spatial import cKDTree

        out[missing] = samples[cKDTree(samples[:, :2]).query(xy[missing], k=1)[1], 2]
    return out
