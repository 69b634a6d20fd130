"""Meshes from a bathymetry raster: the wet mask is the boundary.

A cell is water where its bed is below the shoreline level. Its mask is polygonised exactly at
the cell size (every island and separate water body as the raster has it), after water bodies and
islands smaller than a few cells (pixel noise) are removed and reported, and after cells that
touch only at a corner are joined (so every ring is simple). Then either the wet cell centres
(every ``stride``-th) and the ring vertices are the nodes, triangulated inside the rings
(constrained Delaunay), or the quality mesh of :mod:`.remesh` fills the polygon, its depths
sampled from the raster (bilinear, on wet cells only).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np
import shapely
from scipy import ndimage

from .contour import KEPT_REASON, LevelWater, contour_water, kept_bodies, level_water
from .crs import is_geographic, transform_xy
from .mesh import NO_ROW, RASTER, SHORE, Mesh
from .progress import Progress, as_progress
from .tasks import Runner

MAX_PINCH_ROUNDS = 50
MAX_BACKGROUND_SAMPLES = 1_000_000  # raster cells the quality mesh's size function is built on, at most
NEAR_RING = 0.35  # with STRIDE > 1 or a contour, centres nearer the rings than this many node spacings are left out
SHORES = ("contour", "cells")
NO_DATA = "the raster has no data (every cell is nodata); check the band and its nodata value"
CONTOUR_TOLERANCE = 0.02  # of a cell, times the stride: the contour simplified (a straight shore loses its vertices)


@dataclass(frozen=True)
class Grid:
    """A north-up raster band. ``values (rows, cols) float64``: NaN where there is no data; cell
    ``(r, c)`` spans x from ``x0 + c * dx`` to ``x0 + (c + 1) * dx`` and y from ``y0 - r * dy``
    down to ``y0 - (r + 1) * dy`` (``dx``, ``dy`` > 0). ``crs``: authority id or WKT."""

    values: np.ndarray
    x0: float
    y0: float
    dx: float
    dy: float
    crs: Optional[str] = None

    def __post_init__(self) -> None:
        if self.values.ndim != 2 or min(self.values.shape) < 2:
            raise ValueError(f"the raster must have at least 2 x 2 cells, not {self.values.shape}")
        if not (self.dx > 0 and self.dy > 0 and math.isfinite(self.dx) and math.isfinite(self.dy)):
            raise ValueError("the raster's cells must have a positive size and rows running north to south "
                             "(a rotated or south-up raster: warp it first, e.g. with 'Warp (reproject)')")

    @property
    def shape(self) -> Tuple[int, int]:
        return self.values.shape

    @property
    def extent(self) -> Tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)``: the cells' outer edges."""
        rows, cols = self.values.shape
        return (self.x0, self.y0 - rows * self.dy, self.x0 + cols * self.dx, self.y0)

    def centres(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """``(k, 2)``: the centres of the cells ``(rows[i], cols[i])``."""
        return np.column_stack([self.x0 + (cols + 0.5) * self.dx, self.y0 - (rows + 0.5) * self.dy])

    def sample(self, xy: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """``(q,)``: the values at ``xy (q, 2)`` (the grid's CRS), bilinear between the four
        nearest cell centres, on the ``valid (rows, cols)`` cells only (their weights scaled to
        one); the nearest valid cell's value where none of the four is valid."""
        out = self.bilinear(xy, valid)
        missing = ~np.isfinite(out)
        if missing.any():
            from scipy.spatial import cKDTree

            vr, vc = np.nonzero(valid)
            fc = (xy[missing, 0] - self.x0) / self.dx - 0.5
            fr = (self.y0 - xy[missing, 1]) / self.dy - 0.5
            _, nearest = cKDTree(np.column_stack([vr, vc])).query(np.column_stack([fr, fc]), k=1)
            out[missing] = self.values[vr[nearest], vc[nearest]]
        return out

    def bilinear(self, xy: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """``(q,)``: the values at ``xy (q, 2)`` bilinear between the four nearest cell centres,
        on the ``valid`` cells only (their weights scaled to one); NaN where none of the four is."""
        rows, cols = self.values.shape
        fc = (xy[:, 0] - self.x0) / self.dx - 0.5
        fr = (self.y0 - xy[:, 1]) / self.dy - 0.5
        c0, r0 = np.floor(fc).astype(np.int64), np.floor(fr).astype(np.int64)
        tc, tr = fc - c0, fr - r0
        total = np.zeros(xy.shape[0])
        weight = np.zeros(xy.shape[0])
        for dr, dc, w in ((0, 0, (1 - tr) * (1 - tc)), (0, 1, (1 - tr) * tc), (1, 0, tr * (1 - tc)), (1, 1, tr * tc)):
            r, c = r0 + dr, c0 + dc
            inside = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
            rr, cc = np.clip(r, 0, rows - 1), np.clip(c, 0, cols - 1)
            ok = inside & valid[rr, cc]
            total += np.where(ok, w * np.where(ok, self.values[rr, cc], 0.0), 0.0)
            weight += np.where(ok, w, 0.0)
        out = np.full(xy.shape[0], np.nan)
        good = weight > 1e-12
        out[good] = total[good] / weight[good]
        return out

    def depth_sampler(self, crs: Optional[str], z_is_depth: bool) -> Callable[[np.ndarray], np.ndarray]:
        """``sample(points (q, 2)) -> (q,)``: the depth (positive down) at points in ``crs``
        (transformed to the grid's), bilinear on the cells with data, NaN where it has none:
        a DEPTH_RASTER beside the soundings."""
        from .crs import transform_xy

        valid = np.isfinite(self.values)
        sign = 1.0 if z_is_depth else -1.0

        def sample(points: np.ndarray) -> np.ndarray:
            xy = points if not crs or not self.crs or crs == self.crs else transform_xy(points, crs, self.crs)
            return sign * self.bilinear(xy, valid)

        return sample


def _elevation(grid: Grid, z_is_depth: bool) -> np.ndarray:
    """``(rows, cols)``: the bed's elevation, ``-value`` where the values are depths (NaN kept)."""
    return -grid.values if z_is_depth else grid.values.copy()


def bed_elevation(grid: Grid, shoreline_level: float = 0.0, z_is_depth: bool = True) -> np.ndarray:
    """``(rows, cols)``: the bed's elevation (``-value`` where the values are depths; NaN without
    data); a ``ValueError`` with the fix where the level leaves no water or no land."""
    if not np.isfinite(grid.values).any():
        raise ValueError(NO_DATA)
    elevation = _elevation(grid, z_is_depth)
    check_level(float(np.nanmin(elevation)), float(np.nanmax(elevation)), shoreline_level)
    return elevation


def check_level(low: float, high: float, shoreline_level: float) -> None:
    """A ``ValueError`` with the fix where ``shoreline_level`` leaves no water or no land in a
    raster whose bed lies from ``low`` to ``high``."""
    if not (low < shoreline_level <= high):
        side = "at or below the lowest bed" if shoreline_level <= low else "above the highest bed"
        what = "every cell is land" if shoreline_level <= low else "no cell is land"
        raise ValueError(f"SHORELINE_LEVEL {shoreline_level:g} is {side} elevation in the raster ({low:g} to "
                         f"{high:g}; {what}); give a level inside that range (0 for a raster whose 0 is the "
                         "shoreline), or check DEPTH_CONVENTION")


def raster_land(grid: Grid, z_is_depth: bool, target_crs: Optional[str] = None, level: float = 0.0,
                min_island_cells: int = 4):
    """The land of a raster given for the depths (a DEPTH_RASTER): where its bed is at or above
    ``level``, bounded by the level's contour (as :func:`raster_mesh`'s shore), without its cells
    without data (unknown, not land) and without land smaller than ``min_island_cells``; a shapely
    (Multi)Polygon in ``target_crs`` (default: the grid's), or None where the raster shows none."""
    finite = np.isfinite(grid.values)
    if not finite.any():
        return None
    elevation = _elevation(grid, z_is_depth)
    if not float(np.nanmax(elevation)) >= level:
        return None
    rows, cols = grid.values.shape
    extent = shapely.box(grid.x0, grid.y0 - rows * grid.dy, grid.x0 + cols * grid.dx, grid.y0)
    land = shapely.difference(extent, level_water(elevation, level, grid.x0, grid.y0, grid.dx, grid.dy))
    if not finite.all():  # no data: its edge half-way to the data, as the water's
        unknown = level_water(np.where(finite, 1.0, -1.0), 0.0, grid.x0, grid.y0, grid.dx, grid.dy)
        land = shapely.difference(land, unknown)
        # Where water meets no data, both edges lie half-way: the hair of land between them goes.
        hair = 1e-3 * min(grid.dx, grid.dy)
        land = shapely.buffer(shapely.buffer(land, -hair, join_style="mitre"), hair, join_style="mitre")
    parts = [p for p in shapely.get_parts(land) if p.geom_type == "Polygon" and p.area >= min_island_cells * grid.dx * grid.dy]
    if not parts:
        return None
    land = shapely.multipolygons(parts) if len(parts) > 1 else parts[0]
    return shapely.normalize(_in_target(grid, land, target_crs or grid.crs))


def wet_mask(grid: Grid, shoreline_level: float = 0.0, z_is_depth: bool = True, min_area_cells: int = 4,
             min_island_cells: Optional[int] = None, keep: str = "all") -> LevelWater:
    """The cells below ``shoreline_level`` (bed elevation: ``-value`` when the values are
    depths), without water bodies smaller than ``min_area_cells`` or left out by ``keep``
    (:func:`.contour.kept_bodies`; dropped) and with islands
    smaller than ``min_island_cells`` (default: the same) filled; cells that meet only at a
    corner are joined through one of the dry cells beside them, so that the water is one polygon
    wherever it connects. A :class:`.contour.LevelWater` without its polygon (``values``: the
    filled cells, noise islands and corner joins, given the nearest wet value where they had
    none)."""
    min_island_cells = min_area_cells if min_island_cells is None else min_island_cells
    values = grid.values
    finite = np.isfinite(values)
    elevation = bed_elevation(grid, shoreline_level, z_is_depth)
    wet = finite & (elevation < shoreline_level)
    notes: List[str] = []
    labels, count = ndimage.label(wet)
    sizes = np.bincount(labels.ravel(), minlength=count + 1)
    edge_labels = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    small = np.zeros(count + 1, dtype=bool)
    small[1:] = ~kept_bodies(sizes[1:], np.isin(np.arange(1, count + 1), edge_labels), min_area_cells, keep)
    dropped = np.flatnonzero(small[labels].ravel())
    if dropped.size:
        why = f"smaller than {min_area_cells} cells" if keep == "all" else f"left out by KEEP={keep}"
        notes.append(f"{int(small.sum())} water bodies {why} left out ({dropped.size} cells)")
        wet = wet & ~small[labels]
    dry_labels, dry_count = ndimage.label(~wet, structure=np.ones((3, 3), dtype=bool))
    dry_sizes = np.bincount(dry_labels.ravel(), minlength=dry_count + 1)
    edge = np.unique(np.concatenate([dry_labels[0], dry_labels[-1], dry_labels[:, 0], dry_labels[:, -1]]))
    fill = dry_sizes < min_island_cells
    fill[0] = False
    fill[edge] = False
    filled = fill[dry_labels]
    if filled.any():
        notes.append(f"{int(fill.sum())} islands smaller than {min_island_cells} cells meshed over "
                     f"({int(filled.sum())} cells)")
        wet = wet | filled
    joined = np.zeros_like(wet)
    for _ in range(MAX_PINCH_ROUNDS):
        a, b, c, d = wet[:-1, :-1], wet[:-1, 1:], wet[1:, :-1], wet[1:, 1:]
        pinch_down = a & d & ~b & ~c  # wet top-left and bottom-right only
        pinch_up = b & c & ~a & ~d
        if not (pinch_down.any() or pinch_up.any()):
            break
        for blocks, shift in ((pinch_down, 1), (pinch_up, 0)):  # a dry cell of the top row joins them
            r, q = np.nonzero(blocks)
            wet[r, q + shift] = True
            joined[r, q + shift] = True
    if joined.any():
        notes.append(f"{int(joined.sum())} cells added where water cells met only at a corner")
    values = values.copy()
    no_value = wet & ~finite
    if no_value.any():
        _, (nr, nc) = ndimage.distance_transform_edt(~(wet & finite), return_indices=True)
        values[no_value] = values[nr[no_value], nc[no_value]]
    return LevelWater(polygon=None, wet=wet, values=values, dropped=dropped, dropped_reason=KEPT_REASON[keep],
                      notes=tuple(notes))


def mask_polygon(grid: Grid, wet: np.ndarray):
    """The wet cells as one shapely (Multi)Polygon in the grid's CRS, vertices at the cell
    corners where the boundary turns (every island a hole, every water body a part)."""
    rows, cols = wet.shape
    padded = np.zeros((rows + 2, cols + 2), dtype=bool)
    padded[1:-1, 1:-1] = wet
    segments = []
    # Horizontal cell edges: between padded rows i and i + 1 lies the grid line y0 - i * dy.
    change = padded[:-1, 1:-1] != padded[1:, 1:-1]
    side = padded[1:, 1:-1]  # which side is wet: runs break where it flips (never, once pinches are joined)
    segments.append(_runs(change, side, lambda line, first, last: ((grid.x0 + first * grid.dx, grid.y0 - line * grid.dy),
                                                                   (grid.x0 + last * grid.dx, grid.y0 - line * grid.dy))))
    change = padded[1:-1, :-1] != padded[1:-1, 1:]
    side = padded[1:-1, 1:]
    segments.append(_runs(change.T, side.T, lambda line, first, last: ((grid.x0 + line * grid.dx, grid.y0 - first * grid.dy),
                                                                       (grid.x0 + line * grid.dx, grid.y0 - last * grid.dy))))
    lines = shapely.linestrings(np.concatenate(segments))
    faces = shapely.get_parts(shapely.polygonize(lines.tolist()))
    inner = shapely.point_on_surface(faces)
    coords = shapely.get_coordinates(inner)
    c = np.clip(np.floor((coords[:, 0] - grid.x0) / grid.dx).astype(np.int64), 0, cols - 1)
    r = np.clip(np.floor((grid.y0 - coords[:, 1]) / grid.dy).astype(np.int64), 0, rows - 1)
    water = faces[wet[r, c]]
    if water.size == 0:
        raise ValueError("no water is left in the raster after small water bodies were removed; lower MIN_AREA")
    polygon = shapely.union_all(water) if water.size > 1 else water[0]
    return shapely.normalize(polygon)


def _runs(change: np.ndarray, side: np.ndarray, ends) -> np.ndarray:
    """``(s, 2, 2)``: maximal runs of ``change`` along each row with the same ``side``, as
    segments ``ends(row, first, last)`` (cell-edge indices)."""
    out = []
    flags = change.astype(np.int8) * np.where(side, 1, 2).astype(np.int8)
    padded = np.zeros((flags.shape[0], flags.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = flags
    for kind in (1, 2):
        on = (padded == kind).astype(np.int8)
        step = np.diff(on, axis=1)
        line, first = np.nonzero(step == 1)
        line2, last = np.nonzero(step == -1)
        order, order2 = np.lexsort((first, line)), np.lexsort((last, line2))
        line, first, last = line[order], first[order], last[order2]
        a, b = ends(line, first, last)
        out.append(np.stack([np.column_stack(a), np.column_stack(b)], axis=1))
    return np.concatenate(out)


def _reprojected(grid: Grid, target: Optional[str]) -> bool:
    return bool(target and grid.crs and target != grid.crs)


def _in_target(grid: Grid, polygon, target: Optional[str]):
    """``polygon`` (the grid's CRS) in ``target``: its edges cut every four cells first, so that
    the transformed shape keeps its curves."""
    if not _reprojected(grid, target):
        return polygon
    forward, _ = _to_target(grid, target)
    return shapely.make_valid(shapely.transform(shapely.segmentize(polygon, 4 * max(grid.dx, grid.dy)), forward))


def _to_target(grid: Grid, target: Optional[str]):
    """``(forward, backward)``: coordinate functions from the grid's CRS to ``target`` and back
    (the identity where they are the same)."""
    if not _reprojected(grid, target):
        return (lambda xy: xy), (lambda xy: xy)
    return (lambda xy: transform_xy(xy, grid.crs, target)), (lambda xy: transform_xy(xy, target, grid.crs))


def _strided(wet: np.ndarray, step: int) -> Tuple[np.ndarray, np.ndarray]:
    """``(rows, cols)`` of the wet cells on every ``step``-th row and column (the middle ones)."""
    r, c = np.nonzero(wet)
    if step > 1:
        keep = (r % step == step // 2) & (c % step == step // 2)
        r, c = r[keep], c[keep]
    return r, c


def _cell_size_in_target(grid: Grid, forward) -> float:
    """The side (target units) of a square with the area of a cell at the middle of ``grid`` (a
    :class:`Grid` or a :class:`.windows.RasterFile`)."""
    rows, cols = grid.shape
    corner = np.array([[grid.x0 + cols // 2 * grid.dx, grid.y0 - rows // 2 * grid.dy]])
    square = np.vstack([corner, corner + [grid.dx, 0], corner + [grid.dx, -grid.dy], corner + [0, -grid.dy]])
    return math.sqrt(abs(float(shapely.area(shapely.Polygon(forward(square))))))


def _ring_nodes(polygon, spacing: float) -> Tuple[np.ndarray, np.ndarray]:
    """``(points (p, 2), edges (p, 2))``: every ring of ``polygon`` with vertices added along its
    straight runs every ``spacing`` at most, and its segments as index pairs."""
    points, edges, offset = [], [], 0
    for part in getattr(polygon, "geoms", [polygon]):
        for ring in (part.exterior, *part.interiors):
            coords = np.asarray(ring.coords)[:, :2]
            pieces = []
            for a, b in zip(coords[:-1], coords[1:]):
                count = max(int(math.ceil(float(np.hypot(*(b - a))) / spacing - 1e-9)), 1)
                t = np.arange(count)[:, None] / count
                pieces.append(a + t * (b - a))
            ring_points = np.concatenate(pieces)
            k = ring_points.shape[0]
            points.append(ring_points)
            edges.append(offset + np.column_stack([np.arange(k), (np.arange(k) + 1) % k]))
            offset += k
    return np.concatenate(points), np.concatenate(edges)


def raster_mesh(grid: Grid, *, shoreline_level: float = 0.0, z_is_depth: bool = True, min_area_cells: int = 4,
                min_island_cells: Optional[int] = None, keep: str = "all", shore: str = "contour", stride: int = 1,
                quality=None, target_crs: Optional[str] = None, material=1, numbering: str = "bandwidth",
                engine: str = "auto", progress: Optional[Progress] = None,
                breaklines: Optional[Sequence[np.ndarray]] = None, cluster=None) -> Mesh:
    """The mesh of the water of ``grid``, in ``target_crs`` (default: the grid's; a geographic
    grid needs one in metres). ``shore`` "contour": the water is bounded by the level's contour
    of the bilinear surface through the cell centres (:mod:`.contour`), its nodes at the level;
    "cells": by the wet cells' edges. ``quality`` None: the wet cell centres (every
    ``stride``-th row and column) and the rings' vertices are the nodes; a ``QualityOptions``:
    the quality mesh of the water (Gmsh), depths bilinear from the raster. Water bodies under
    ``min_area_cells`` (and others by ``keep``, see :func:`.contour.kept_bodies`) are left out,
    islands under ``min_island_cells`` (default: ``min_area_cells``) meshed over.
    ``dropped_rows`` are flat cell indices (``row * cols + col``) of the wet cells left out.
    ``breaklines`` (quality mesh only, in ``target_crs``): lines the element edges follow.
    ``cluster``: where the quality mesh's strips run (a :class:`.tasks.Cluster`; None: here)."""
    progress = as_progress(progress)
    if int(stride) != stride or stride < 1:
        raise ValueError(f"STRIDE must be a whole number of at least 1, not {stride!r}")
    if shore not in SHORES:
        raise ValueError(f"unknown shore {shore!r}; choose one of {', '.join(SHORES)}")
    min_island_cells, target, forward, backward, cell = raster_frame(grid, target_crs, min_area_cells,
                                                                     min_island_cells)
    if shore == "cells":
        water = wet_mask(grid, shoreline_level, z_is_depth, min_area_cells, min_island_cells, keep)
        progress.report(0.05, f"wet mask: {int(water.wet.sum())} of {water.wet.size} cells below {shoreline_level:g}")
        polygon = mask_polygon(grid, water.wet)
    else:
        elevation = bed_elevation(grid, shoreline_level, z_is_depth)
        water = contour_water(grid.values, elevation, shoreline_level, grid.x0, grid.y0, grid.dx, grid.dy,
                              min_area_cells, min_island_cells, keep, area_scale=cell * cell / (grid.dx * grid.dy))
        progress.report(0.05, f"the {shoreline_level:g} contour: {int(water.wet.sum())} of {water.wet.size} cell "
                              "centres in the water")
        # Simplified a little: straight shores lose the vertex on every cell edge they cross.
        polygon = shapely.simplify(water.polygon, CONTOUR_TOLERANCE * stride * max(grid.dx, grid.dy),
                                   preserve_topology=True)
    for note in water.notes:
        progress.report(0.05, note)
    polygon = _in_target(grid, polygon, target)
    parts = list(getattr(polygon, "geoms", [polygon]))
    progress.report(0.15, f"water polygon: {len(parts)} parts, {sum(len(p.interiors) for p in parts)} islands")
    cols = grid.values.shape[1]
    dropped_rows = water.dropped.astype(np.int64)
    dr, dc = np.divmod(dropped_rows, cols)
    dropped_xyz = np.column_stack([forward(grid.centres(dr, dc)), grid.values[dr, dc]]) if dropped_rows.size else \
        np.zeros((0, 3))
    level_value = -shoreline_level if z_is_depth else shoreline_level
    surface = _Surface.of_grid(grid, water, level_value if shore == "contour" else None, forward, backward)
    if quality is None:
        if breaklines:
            raise ValueError("BREAKLINES with a raster are followed by the quality mesh (NODES=1) only")
        mesh = _cell_mesh(grid, water, polygon, stride, cell, surface, forward, engine, material,
                          near_rings=shore == "contour", progress=progress.step(0.15, 0.95))
    else:
        from .remesh import bed_mesh

        bed = _raster_bed(grid, water, surface, forward, cell, stride, z_is_depth, quality.element_size)
        if shore == "cells":
            # The quality mesh's rings are resampled at the element size: the stair steps of the
            # cells below half a cell are noise to it (and cost every buffer of the size function).
            domain = shapely.simplify(polygon, 0.5 * cell, preserve_topology=True)
        else:
            domain = polygon
        with Runner(cluster) as runner:
            mesh = bed_mesh(bed, domain, quality, crs=target, z_is_depth=z_is_depth, material=material,
                            numbering=numbering, progress=progress.step(0.15, 0.95), breaklines=breaklines,
                            shore=surface.shore_of(domain), runner=runner)

    mesh = replace(mesh, crs=target, z_is_depth=z_is_depth, dropped_rows=dropped_rows, dropped_xyz=dropped_xyz,
                   dropped_reasons=(water.dropped_reason,) * dropped_rows.size, boundary=polygon)
    return mesh.numbered(numbering) if quality is None else mesh


def raster_frame(grid, target_crs: Optional[str], min_area_cells: int, min_island_cells: Optional[int]):
    """``(min_island_cells, target, forward, backward, cell)`` of ``grid`` (a :class:`Grid` or a
    :class:`.windows.RasterFile`): the smallest island checked (default: ``min_area_cells``), the
    CRS to mesh in (a ``ValueError`` for one in degrees), the transforms to it and back, and a
    cell's side in it."""
    min_island_cells = min_area_cells if min_island_cells is None else min_island_cells
    if min_area_cells < 1 or min_island_cells < 1:
        raise ValueError(f"MIN_AREA and MIN_ISLAND must be at least 1 cell, not {min_area_cells!r} and "
                         f"{min_island_cells!r}")
    target = target_crs or grid.crs
    if target and is_geographic(target):
        raise ValueError("a raster in degrees is meshed in a projected CRS in metres: give TARGET_CRS, or leave it "
                         "empty to let AutoMesh pick the UTM zone")
    forward, backward = _to_target(grid, target)
    return min_island_cells, target, forward, backward, _cell_size_in_target(grid, forward)


class _Surface:
    """The depths of the raster's water at points of the target CRS: bilinear between the cell
    centres, on every cell with data (``level_value`` set: the contour's surface, land cells
    and all, and the level itself on the shore) or on the wet cells only (the cells' shore).
    ``sample(xy (q, 2) in the raster's CRS) -> (q,)``: the raster's values there; ``extent``
    (xmin, ymin, xmax, ymax) and ``cell`` (dx, dy): the raster's."""

    def __init__(self, sample: Callable[[np.ndarray], np.ndarray], extent: tuple, cell: Tuple[float, float],
                 level_value: Optional[float], forward, backward) -> None:
        self.sample = sample
        self.level_value = level_value
        self.forward, self.backward = forward, backward
        self.extent = extent
        self.cell = cell
        self.margin = 1e-3 * min(cell)

    @classmethod
    def of_grid(cls, grid: Grid, water, level_value: Optional[float], forward, backward) -> _Surface:
        values = Grid(values=water.values, x0=grid.x0, y0=grid.y0, dx=grid.dx, dy=grid.dy, crs=grid.crs)
        valid = np.isfinite(water.values) if level_value is not None else water.wet
        return cls(lambda xy: values.sample(xy, valid), grid.extent, (grid.dx, grid.dy), level_value, forward,
                   backward)

    def at(self, points: np.ndarray, on_shore: Optional[np.ndarray] = None) -> np.ndarray:
        """``(q,)``: the values at ``points (q, 2)``; with a level, ``on_shore (q,) bool`` (default:
        :meth:`off_the_edge`) take the level's value."""
        values = self.sample(self.backward(points))
        if self.level_value is not None:
            values[self.off_the_edge(points) if on_shore is None else on_shore] = self.level_value
        return values

    def off_the_edge(self, points: np.ndarray) -> np.ndarray:
        """``(q,) bool``: with a level, the ring points ``points (q, 2)`` not on the raster's edge
        (on the contour); none for the cells' shore."""
        if self.level_value is None:
            return np.zeros(points.shape[0], dtype=bool)
        local = self.backward(points)
        x0, y0, x1, y1 = self.extent
        m = self.margin
        return ((local[:, 0] > x0 + m) & (local[:, 0] < x1 - m) & (local[:, 1] > y0 + m) & (local[:, 1] < y1 - m))

    def shore_of(self, domain):
        """The rings of ``domain`` (target CRS) that are the level's contour, as lines (None for
        the cells' shore, whose nodes take the cells' depths)."""
        if self.level_value is None:
            return None
        edge = shapely.segmentize(shapely.box(*self.extent).boundary, 4 * max(self.cell))
        edge_lines = shapely.linestrings(self.forward(shapely.get_coordinates(edge)))
        return shapely.difference(shapely.boundary(domain), shapely.buffer(edge_lines, 10 * self.margin))


def _cell_mesh(grid: Grid, water, polygon, stride: int, cell: float, surface: _Surface, forward, engine: str,
               material, near_rings: bool, progress: Progress) -> Mesh:
    """The wet cell centres (every ``stride``-th) and the rings' vertices as nodes, triangulated
    inside the rings; the centres nearer the rings than NEAR_RING of the node spacing left out
    with a stride or a contour shore (they would make slivers)."""
    from .engine import constrained_delaunay, pythoncdt_version, resolve
    from .triangulate import centre_of, triangulate

    spacing = stride * cell
    ring_xy, ring_edges = _ring_nodes(polygon, spacing)
    r, c = _strided(water.wet, stride)
    centres = forward(grid.centres(r, c))
    if stride > 1 or near_rings:
        near = _near_rings(polygon, centres, NEAR_RING * spacing)
        centres, r, c = centres[~near], r[~near], c[~near]
    on_shore = surface.off_the_edge(ring_xy)
    ring_z = surface.at(ring_xy, on_shore)
    xy = np.vstack([ring_xy, centres])
    z = np.concatenate([ring_z, water.values[r, c]])
    shore = np.concatenate([on_shore, np.zeros(centres.shape[0], dtype=bool)])
    progress.report(0.1, f"{centres.shape[0]} cell centres and {ring_xy.shape[0]} ring vertices")
    if resolve(engine) == "pythoncdt":
        centre = centre_of(xy)
        triangles, neighbours, vertices = constrained_delaunay(xy - centre, ring_edges, inside_rings=True,
                                                               what="the raster's wet cells")
        keep = np.ones(triangles.shape[0], dtype=bool)
        if vertices.shape[0] > xy.shape[0]:  # rings never cross; a split would only come from rounding
            extra = vertices[xy.shape[0]:] + centre
            xy = np.vstack([xy, extra])
            z = np.concatenate([z, surface.at(extra)])
            shore = np.concatenate([shore, surface.off_the_edge(extra)])
        how = f"PythonCDT {pythoncdt_version()}, constrained by the rings"
    else:
        triangulated = triangulate(xy, engine)
        triangles, neighbours = triangulated.triangles, triangulated.neighbours
        centroid = xy[triangles].mean(axis=1)
        shapely.prepare(polygon)
        keep = shapely.contains_xy(polygon, centroid[:, 0], centroid[:, 1])
        how = "scipy Qhull, elements whose centroid is in the water (pip install pythoncdt follows the rings exactly)"
    progress.report(0.9, f"triangulation ({how}): {int(keep.sum())} elements")
    from .topology import boundary_edges_of, boundary_rings

    # The rings from the triangulation's neighbours: linear, where matching all edges of ten
    # million elements would take most of the run.
    rings = boundary_rings(xy, triangles[keep], boundary_edges_of(triangles, neighbours, keep))
    mesh = Mesh.from_input(np.column_stack([xy, z]), triangles[keep], material=material, rings=rings)
    used = np.zeros(xy.shape[0], dtype=bool)  # from_input keeps the nodes of the elements, in order
    used[np.unique(triangles[keep])] = True
    source = np.where(shore[used], SHORE, RASTER).astype(np.int8)
    return replace(mesh, node_rows=np.full(mesh.nodes.shape[0], NO_ROW, dtype=np.int64), depth_source=source,
                   data_distance=np.zeros(source.size))


def _near_rings(polygon, points: np.ndarray, distance: float) -> np.ndarray:
    """``(q,) bool``: ``points (q, 2)`` within ``distance`` of the rings of ``polygon``: the
    candidates found by a KD-tree of the rings' points every half ``distance``, then measured
    exactly against the ring segments near them (GEOS's distance to a whole coastline per point
    is far slower)."""
    from scipy.spatial import cKDTree

    shore = shapely.boundary(polygon)
    dense = shapely.get_coordinates(shapely.segmentize(shore, 0.5 * distance))
    found, _ = cKDTree(dense).query(points, k=1, distance_upper_bound=1.5 * distance)
    candidates = np.flatnonzero(np.isfinite(found))
    near = np.zeros(points.shape[0], dtype=bool)
    if candidates.size:
        coords, index = shapely.get_coordinates(shapely.get_parts(shore), return_index=True)
        same_ring = index[1:] == index[:-1]
        segments = shapely.linestrings(np.stack([coords[:-1][same_ring], coords[1:][same_ring]], axis=1))
        hits, _ = shapely.STRtree(segments).query(shapely.points(points[candidates]), predicate="dwithin",
                                                  distance=distance)
        near[candidates[np.unique(hits)]] = True
    return near


def sample_step(wet_count: int, element_size: float, stride: int, cell: float) -> int:
    """Every how many cells (in each direction) a wet cell centre is a sample of the size
    function: about two per element, at most MAX_BACKGROUND_SAMPLES of them."""
    per_element = max(int(0.5 * (element_size or stride * cell) / cell), 1)
    return max(per_element, int(math.ceil(math.sqrt(wet_count / MAX_BACKGROUND_SAMPLES))))


def _raster_bed(grid: Grid, water, surface: _Surface, forward, cell: float, stride: int, z_is_depth: bool,
                element_size: float = 0.0):
    """The :class:`..remesh.Bed` of the raster: wet cell centres as the size function's samples
    (:func:`sample_step`), depths from ``surface``."""
    wet_count = int(water.wet.sum())
    step = sample_step(wet_count, element_size, stride, cell)
    r, c = _strided(water.wet, step)
    if r.size < 3:
        r, c = np.nonzero(water.wet)
    return surface_bed(forward(grid.centres(r, c)), water.values[r, c], step * cell,
                       max(wet_count // (stride * stride), 3), surface, z_is_depth)


def surface_bed(xy: np.ndarray, values: np.ndarray, spacing: float, count: int, surface: _Surface, z_is_depth: bool):
    """The :class:`..remesh.Bed` whose size samples are ``xy (k, 2)`` (target CRS) with the
    raster's ``values (k,)`` there, ``spacing`` apart, standing for ``count`` data points, and
    whose nodes take their depths from ``surface``."""
    from .remesh.bed import Bed, NodeDepths

    sign = 1.0 if z_is_depth else -1.0  # the Bed speaks depth, positive down
    samples = np.column_stack([xy, sign * values])
    contour = surface.level_value is not None

    def depths(points: np.ndarray, element_size: np.ndarray, on_shore: np.ndarray) -> NodeDepths:
        value = sign * surface.at(points, on_shore if contour else None)
        source = np.where(on_shore & contour, SHORE, RASTER).astype(np.int8)
        note = f"depths: {points.shape[0]} nodes sampled bilinearly from the raster"
        if contour:
            note += f", {int(on_shore.sum())} on the contour at the level"
        return NodeDepths(depth=value, source=source, distance=np.zeros(points.shape[0]), note=note)

    return Bed(samples=samples, spacing=np.full(xy.shape[0], spacing), count=count, depths=depths)
