"""The CHETN-VI-47 pipeline: ``generate_mesh`` chains the six steps, ``find_boundary`` runs
steps 1 to 3 alone, and ``mesh_within_boundary`` runs steps 4 to 6 inside a boundary given by
the caller. Each returns what the next step or the writers take: a :class:`Boundary` or a
:class:`Mesh`."""

from __future__ import annotations

import threading
from dataclasses import replace
from typing import List, Optional, Sequence, Tuple

import numpy as np
import shapely
from scipy.spatial import cKDTree

from . import engine as engines
from . import scatter as sc
from .boundary import BOUNDARY_METHODS, Boundary, detect_boundary
from .filtering import FILTERS, filter_elements
from .memory import reusing_freed_memory
from .mesh import NO_ROW, NUMBERINGS, Mesh
from .progress import Progress, as_progress
from .rows import row_all
from .shoreline import DRY_SHARE, Shoreline, breakline_segments, check_lines, densified, lines_within, noded_lines
from .spacing import nearest_nodes
from .topology import bandwidth_order, boundary_edges_of, boundary_rings, box_side, canonical_rings, spatial_order
from .triangulate import Triangulation, centre_of, triangulate, triangulate_constrained
from .units import places_text


def _check_choices(boundary_method: Optional[str], rule: str, material, numbering: str = "input") -> None:
    if boundary_method is not None and boundary_method not in BOUNDARY_METHODS:
        raise ValueError(
            f"unknown boundary method {boundary_method!r}; choose one of {', '.join(BOUNDARY_METHODS)}"
        )
    if rule not in FILTERS:
        raise ValueError(f"unknown filter {rule!r}; choose one of {', '.join(FILTERS)}")
    if np.ndim(material) == 0 and (int(material) != material or material < 1):
        raise ValueError(f"material must be an integer of at least 1, not {material!r}")
    if numbering not in NUMBERINGS:
        raise ValueError(f"unknown numbering {numbering!r}; choose one of {', '.join(NUMBERINGS)}")


def _dropped(scatter: sc.ScatterSet, meshed: np.ndarray, triangles_local: np.ndarray,
             extra_dropped: Sequence[tuple], inputs: int) -> tuple:
    """``(rows (d,), reasons)``: the scatter set's own drops, then ``extra_dropped`` (pairs of
    local indices into ``meshed`` and a reason), then every meshed input node (row below
    ``inputs``; the rest are breakline vertices) in no triangle."""
    dropped: List[np.ndarray] = [scatter.dropped]
    reasons: List[str] = list(scatter.dropped_reasons)
    accounted = meshed >= inputs  # a breakline vertex in no element is no loss
    accounted[triangles_local.ravel()] = True
    for local, reason in extra_dropped:
        local = local[~accounted[local]]
        accounted[local] = True
        dropped.append(meshed[local])
        reasons.extend([reason] * local.size)
    orphans = np.flatnonzero(~accounted)
    dropped.append(meshed[orphans])
    reasons.extend([sc.NO_ELEMENT] * orphans.size)
    rows = np.concatenate(dropped).astype(np.int64)
    order = np.argsort(rows, kind="stable")
    return rows[order], tuple(reasons[i] for i in order)


def _assemble(scatter: sc.ScatterSet, meshed: np.ndarray, triangulation: Triangulation, keep: np.ndarray,
              boundary_polygon, material, z_is_depth: bool, numbering: str, rings_local=None,
              inputs: Optional[int] = None, isolated_rows: Optional[np.ndarray] = None,
              more_dropped: Sequence[tuple] = ()) -> Mesh:
    """The Mesh of the kept triangles over the ``meshed`` subset of the scatter set.

    ``rings_local``: the kept triangles' boundary rings on ``meshed``, where already known; else
    they are traced from the triangulation's neighbours (linear, unlike matching all edges).
    ``inputs``: the number of input rows, where ``scatter.xyz`` also holds breakline vertices
    after them (made nodes: no input row, never dropped). ``isolated_rows``: rows the boundary
    left in no element as isolated (reported with that reason). ``more_dropped``: further pairs
    of local indices into ``meshed`` and the reason they are in no element.
    """
    inputs = scatter.xyz.shape[0] if inputs is None else inputs
    triangles_local = triangulation.triangles[keep]
    if rings_local is None and triangles_local.shape[0]:
        edges = boundary_edges_of(triangulation.triangles, triangulation.neighbours, keep)
        rings_local = boundary_rings(scatter.xyz[meshed, :2], triangles_local, edges)
    if triangles_local.shape[0] == 0:
        raise ValueError(
            "no element is left after filtering: every element lay outside the boundary or had three "
            "boundary nodes (the paper's rule); use the centroid filter, or give more nodes")
    rows, reasons = _dropped(scatter, meshed, triangles_local,
                             [(triangulation.left_out, sc.COINCIDENT), (triangulation.degenerate, sc.DEGENERATE),
                              (np.flatnonzero(np.isin(meshed, isolated_rows)) if isolated_rows is not None
                               else np.zeros(0, np.int64), sc.ISOLATED), *more_dropped],
                             inputs)
    # The meshed nodes are in the canonical spatial order: number them on it (cheap, local sorts).
    node_order = meshed[bandwidth_order(triangles_local, meshed.size, rings=rings_local)] if numbering == "bandwidth" \
        else None
    mesh = Mesh.from_input(
        scatter.xyz, meshed[triangles_local], material=material, boundary=boundary_polygon,
        rings=None if rings_local is None else [meshed[r] for r in rings_local],
        dropped_rows=rows, dropped_reasons=reasons, crs=scatter.crs, z_is_depth=z_is_depth, node_order=node_order)
    if inputs < scatter.xyz.shape[0]:
        mesh.node_rows[mesh.node_rows >= inputs] = NO_ROW
    assert int((mesh.node_rows != NO_ROW).sum()) + rows.size == inputs, "every node is meshed or dropped"
    return mesh


ON_LAND_WARNING = 0.01  # share of the soundings on land above which the log warns: a coarse or shifted coastline


def _set_aside_on_land(scatter: sc.ScatterSet, shoreline: Optional[Shoreline],
                       progress: Optional[Progress] = None) -> sc.ScatterSet:
    """``scatter`` with its usable nodes on land (inside LAND, outside WATER) set aside; a node
    on the shoreline itself (to within 1e-9 of the extent) is water. More than ON_LAND_WARNING
    of them on land is a warning, with its likely causes."""
    if shoreline is None or not shoreline.given:
        return scatter
    xy = scatter.usable_xy
    tolerance = 1e-9 * max(box_side(xy) if xy.size else 1.0, 1.0)
    dry = as_progress(progress).during(shoreline.on_land, xy, tolerance)
    outside = shoreline.outside_extent(xy) & ~dry
    if (dry | outside).all():
        raise ValueError("every node is on land (outside WATER or inside LAND) or outside the EXTENT; check that the "
                         "shoreline layers, the EXTENT and the points overlap and are in the right CRS")
    share = float(dry.mean()) if dry.size else 0.0
    if share > ON_LAND_WARNING:
        as_progress(progress).warn(
            f"{int(dry.sum()):,} of the {dry.size:,} soundings ({100 * share:.1f}%) lie on land by the shoreline "
            "and are dropped: the coastline may be too coarse for the survey (a small-scale coastline cuts off "
            "creeks and shallows), shifted (another datum or CRS), or of another date than the survey; the "
            "dropped nodes show where")
    return sc.ScatterSet(xyz=scatter.xyz, usable=scatter.usable[~(dry | outside)],
                         dropped=np.concatenate([scatter.dropped, scatter.usable[dry], scatter.usable[outside]]),
                         dropped_reasons=scatter.dropped_reasons + (sc.ON_LAND,) * int(dry.sum())
                         + (sc.OUTSIDE_EXTENT,) * int(outside.sum()), crs=scatter.crs)


def _with_breaklines(scatter: sc.ScatterSet, meshed: np.ndarray, breaklines, engine: str) -> tuple:
    """``(scatter, meshed, edges (e, 2) or None)``: the breaklines' vertices added to the scatter
    set after its input rows (a vertex within 1e-6 of the extent of a node is that node), their
    segments as constrained edges between local indices of ``meshed``. A vertex without z takes
    it from the soundings' TIN."""
    lines = noded_lines(check_lines(breaklines))
    if not lines:
        return scatter, meshed, None
    engines.require_constraints(engine)
    xy = scatter.xyz[meshed, :2]
    tree = cKDTree(xy)
    typical = float(np.median(tree.query(xy, k=2, workers=-1)[0][:, 1]))
    vertices, edges = breakline_segments(densified(lines, tree, typical))
    extent = float(np.ptp(np.vstack([xy, vertices[:, :2]]), axis=0).max())
    distance, nearest = tree.query(vertices[:, :2], k=1)
    snapped = distance <= 1e-6 * extent
    new = np.flatnonzero(~snapped)
    missing = new[~np.isfinite(vertices[new, 2])]
    if missing.size:
        vertices[missing, 2] = _tin_values(scatter.xyz[meshed], vertices[missing, :2])
    local = np.where(snapped, nearest, -1)
    local[new] = meshed.size + np.arange(new.size)
    inputs = scatter.xyz.shape[0]
    xyz = np.vstack([scatter.xyz, vertices[new]])
    meshed = np.concatenate([meshed, inputs + np.arange(new.size)])
    edges = local[edges]
    edges = edges[edges[:, 0] != edges[:, 1]]
    return replace(scatter, xyz=xyz), meshed, edges


def _tin_values(xyz: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``(q,)``: z of ``xyz (n, 3)`` interpolated linearly on their Delaunay TIN at ``points (q, 2)``."""
    from .remesh.depths import linear_depths

    tin = triangulate(xyz[:, :2])
    return linear_depths(xyz, tin.triangles, points)[0]


def _triangulation(scatter: sc.ScatterSet, meshed: np.ndarray, edges: Optional[np.ndarray], engine: str,
                   with_nearest: bool) -> tuple:
    """``(scatter, meshed, triangulation, nearest or None)``: the Delaunay triangulation of the
    meshed nodes (constrained by ``edges`` where given; the points the engine adds where edges
    cross are appended to the scatter set and ``meshed``, z from the TIN), and the carving's
    nearest-node query where asked for."""
    xy = scatter.xyz[meshed, :2]
    if edges is None:
        if with_nearest:
            triangulation, nearest = _triangulate_with_nearest(xy, engine)
            return scatter, meshed, triangulation, nearest
        return scatter, meshed, triangulate(xy, engine, ordered=True), None
    triangulation, added = triangulate_constrained(xy, edges)
    if added.shape[0]:
        z = _tin_values(scatter.xyz[meshed], added)
        rows = scatter.xyz.shape[0] + np.arange(added.shape[0])
        scatter = replace(scatter, xyz=np.vstack([scatter.xyz, np.column_stack([added, z])]))
        meshed = np.concatenate([meshed, rows])
    nearest = None
    if with_nearest:
        mxy = scatter.xyz[meshed, :2]
        nearest = nearest_nodes(mxy - centre_of(mxy), workers=-1)
    return scatter, meshed, triangulation, nearest


@reusing_freed_memory
def find_boundary(xyz, method: str = "adaptive", *, tightness: float = 1.0,
                  progress: Optional[Progress] = None, engine: str = "auto",
                  shoreline: Optional[Shoreline] = None) -> Boundary:
    """Steps 1 to 3 on ``xyz (n, 3)``: the boundary, its rings as input rows and its polygon with
    the nodes' z at its vertices. Nodes without a depth and repeated positions are left out.
    ``shoreline``: the polygon is the detected one inside WATER and outside LAND (its rings
    stay the detected ones), as in :func:`generate_mesh`: detected on all the nodes, those on
    land too, so that it reaches past the shoreline that cuts it."""
    _check_choices(method, FILTERS[0], 1)
    scatter = sc.read_scatter_set(xyz)
    meshed = _in_spatial_order(scatter)
    triangulation = nearest = None
    if method != "chetn":
        triangulation, nearest = _triangulate_with_nearest(scatter.xyz[meshed, :2], engine)
    found = _detect(scatter.xyz[meshed], method, tightness, as_progress(progress), triangulation, nearest)
    rings = canonical_rings(scatter.xyz[:, :2], [meshed[r] for r in found.rings])
    polygon = shoreline.clip(found.polygon) if shoreline is not None and shoreline.given else found.polygon
    return Boundary(rings=tuple(rings), polygon=polygon)


def _in_spatial_order(scatter: sc.ScatterSet) -> np.ndarray:
    """The usable nodes in the canonical spatial order: nodes near in space are near in memory,
    which makes every step after faster; the order depends on the positions alone."""
    return scatter.usable[spatial_order(scatter.usable_xy)]


def _triangulate_with_nearest(xy: np.ndarray, engine: str) -> tuple:
    """``(triangulation, nearest nodes)`` of ``xy (k, 2)`` (in the canonical spatial order): the
    carving's nearest-node query needs only the positions, so it runs in a second thread while
    the engine triangulates (both release Python's lock; two cores take half the time)."""
    from concurrent.futures import ThreadPoolExecutor

    local = xy - centre_of(xy)
    triangulated = threading.Event()
    with ThreadPoolExecutor(max_workers=1) as pool:
        # One thread for the query while the engine has the other core (with both, the two
        # fought over two cores: 3.4-4.0 s against 2.6-3.0 s at a million nodes), every core after.
        nearest = pool.submit(nearest_nodes, local, workers=1, all_cores_once=triangulated)
        try:
            triangulation = triangulate(xy, engine, ordered=True)
        finally:
            triangulated.set()
        return triangulation, nearest.result()


def _detect(xyz: np.ndarray, method: str, tightness: float, progress: Progress,
            triangulation: Optional[Triangulation] = None, nearest=None) -> Boundary:
    """The boundary of the nodes ``xyz (k, 3)``, found on coordinates shifted to their centre
    (the polygon unshifted, with z)."""
    xy = xyz[:, :2]
    return detect_boundary(xy - centre_of(xy), method, progress, triangulation=triangulation,
                           tightness=tightness, polygon_xyz=xyz, nearest=nearest)


@reusing_freed_memory
def generate_mesh(xyz, *, boundary_method: str = "adaptive", filter: str = "centroid",
                  material=1, progress: Optional[Progress] = None,
                  crs: Optional[str] = None, tightness: float = 1.0, z_is_depth: bool = True,
                  engine: str = "auto", numbering: str = "bandwidth", shoreline: Optional[Shoreline] = None,
                  breaklines: Optional[Sequence[np.ndarray]] = None) -> Mesh:
    """The whole AutoMesh method on ``xyz (n, 3)``: scatter set, boundary, Delaunay, filter.

    ``filter`` is ``"centroid"`` (keep elements whose centroid is inside the boundary) or
    ``"boundary-nodes"`` (the paper's rule: delete elements with three boundary nodes).
    ``boundary_method`` is ``"adaptive"`` (default: islands, separate water bodies, local
    spacing) or ``"chetn"`` (the paper's tracing); ``tightness`` tunes ``"adaptive"``.
    ``crs`` (authority id or WKT) and ``z_is_depth`` are carried to the Mesh. ``engine``: the
    Delaunay engine (``"auto"``: PythonCDT where installed, else scipy's Qhull). ``numbering``:
    ``"bandwidth"`` (reverse Cuthill-McKee, what AdH's solver needs) or ``"input"`` (input order).
    ``shoreline``: WATER and LAND polygons; nodes on land are dropped ("on land") and elements
    whose centroid is on land removed. ``breaklines``: ``(k, 3)`` lines (z NaN where none) that
    element edges follow (constrained edges, PythonCDT), their vertices made nodes.
    """
    _check_choices(boundary_method, filter, material, numbering)
    progress = as_progress(progress)
    scatter = sc.read_scatter_set(xyz, crs=crs)
    inputs = scatter.xyz.shape[0]
    progress.report(0.02, f"scatter set: {scatter.usable.size} usable nodes, {scatter.dropped.size} set aside")
    meshed = _in_spatial_order(scatter)
    with_shoreline = shoreline is not None and shoreline.given
    if breaklines:
        engines.require_constraints(engine)  # before the long steps
    if boundary_method == "chetn":
        found = _detect(scatter.xyz[meshed], boundary_method, tightness, progress.step(0.02, 0.7))
        progress.report(0.7, f"boundary: {found.nodes.size} boundary nodes")
        triangulation = None if with_shoreline or breaklines else triangulate(scatter.xyz[meshed, :2], engine,
                                                                              ordered=True)
    else:
        # Methods that carve the triangulation get it first, so Delaunay runs once.
        scatter, meshed, triangulation, nearest = _triangulation(scatter, meshed, None, engine, True)
        progress.report(0.5, triangulation.describe())
        found = _detect(scatter.xyz[meshed], boundary_method, tightness, progress.step(0.5, 0.9), triangulation,
                        nearest)
        progress.report(0.9, f"boundary: {found.nodes.size} boundary nodes in {len(found.rings)} rings")
    if boundary_method != "chetn" and not with_shoreline:
        note = _holes_note(found.polygon)
        if note:
            progress.report(0.9, note)
    boundary_rows = meshed[found.nodes]
    isolated_rows = meshed[found.isolated] if found.isolated is not None else None
    polygon = found.polygon
    if with_shoreline or breaklines:
        # The boundary comes from all the soundings (those on land too: the detected domain then
        # reaches past the shoreline, which cuts it exactly); the mesh is then made again on the
        # soundings in the water, constrained by the lines, and the centroid rule keeps its water
        # (a line over land adds no web).
        if with_shoreline:
            polygon = progress.step(0.9, 0.92).during(shoreline.clip, found.polygon)
            progress.report(0.92, "shoreline: the detected water cut by WATER and LAND")
            scatter = _set_aside_on_land(scatter, shoreline, progress.step(0.92, 0.94))
            meshed = _in_spatial_order(scatter)
            progress.report(0.94, f"shoreline: {scatter.dropped_reasons.count(sc.ON_LAND)} "
                                  "soundings on land set aside")
        lines = lines_within(breaklines, polygon) if breaklines else None
        scatter, meshed, edges = _with_breaklines(scatter, meshed, lines, engine) if lines else (scatter, meshed, None)
        scatter, meshed, triangulation, _ = _triangulation(scatter, meshed, edges, engine, False)
        found = Boundary(rings=(), polygon=polygon)  # its carving and rings were of the other triangles
    if triangulation is not None and (boundary_method == "chetn" or with_shoreline or breaklines):
        progress.report(0.95, triangulation.describe())
    xy = scatter.xyz[meshed, :2]
    boundary_mask = np.isin(meshed, boundary_rows)
    rings = None
    if found.kept is not None:
        # The carved triangles are exactly those whose centroid is inside; the paper's rule then
        # also deletes those of them whose three nodes are boundary nodes.
        keep = found.kept.copy()
        if filter == "boundary-nodes":
            keep &= ~row_all(boundary_mask[triangulation.triangles])
        else:
            rings = found.rings  # the rings of exactly these triangles
    else:
        keep = filter_elements(xy, triangulation.triangles, rule=filter, boundary_polygon=polygon,
                               boundary_mask=boundary_mask)
        if with_shoreline and filter == "boundary-nodes":  # the paper's rule tests no centroid: the shore does
            keep &= ~shoreline.excludes(xy[triangulation.triangles].mean(axis=1))
    progress.report(0.97 if with_shoreline else 1.0, f"filter ({filter}): kept {int(keep.sum())} of {keep.size} triangles")
    more_dropped = []
    if with_shoreline:
        keep, more_dropped = _dry_elements_dropped(xy, triangulation.triangles, keep, shoreline, progress.step(0.97, 1.0))
    return _assemble(scatter, meshed, triangulation, keep, polygon, material, z_is_depth, numbering, rings, inputs,
                     isolated_rows, more_dropped)


def _dry_elements_dropped(xy: np.ndarray, triangles: np.ndarray, keep: np.ndarray, shoreline: Shoreline,
                          progress: Progress) -> Tuple[np.ndarray, list]:
    """``(keep, more_dropped)``: ``keep`` without the elements more than DRY_SHARE on land (a
    soundings mesh's triangle reaches from sounding to sounding, across a spit or a creek's bank),
    and the pair (their nodes now in no element, CROSSES_LAND) for :func:`_assemble`. The log
    says how many and where."""
    kept = np.flatnonzero(keep)
    share = shoreline.dry_shares(xy[triangles[kept]], progress)
    dry = kept[share > DRY_SHARE]
    if dry.size == 0:
        progress.report(1.0, f"shoreline: no element is more than {100 * DRY_SHARE:g}% on land")
        return keep, []
    keep = keep.copy()
    keep[dry] = False
    dry_area = share[share > DRY_SHARE] * shapely.area(shapely.polygons(xy[triangles[dry]]))
    places = [tuple(point) for point in xy[triangles[dry]].mean(axis=1)]
    progress.report(1.0, "shoreline: " + places_text(
        "element", "elements", list(dry_area), places,
        f"more than {100 * DRY_SHARE:g}% on land (triangles from sounding to sounding across a spit, a bank or a "
        "headland) dropped; the land they covered") + "; their nodes left in no element are in OUTPUT_DROPPED")
    return keep, [(np.unique(triangles[dry]), sc.CROSSES_LAND)]


def _holes_note(polygon) -> Optional[str]:
    """A log line on the holes of the detected water, which nodes alone cannot tell islands from
    gaps in the data by; None where there are none."""
    holes = [shapely.Polygon(ring) for part in getattr(polygon, "geoms", [polygon]) for ring in part.interiors]
    if not holes:
        return None
    places = [(float(p.x), float(p.y)) for p in (hole.representative_point() for hole in holes)]
    return places_text("hole", "holes", [hole.area for hole in holes], places,
                       "in the soundings' outline, meshed as land: islands, or gaps in the data, which nodes alone "
                       "cannot tell apart (give LAND or WATER where they are water)")


def _rings_on_polygon(xy: np.ndarray, polygon, tolerance: float) -> np.ndarray:
    """``(n,) bool``: nodes on the polygon's rings (within ``tolerance``)."""
    lines = shapely.boundary(polygon)
    return shapely.dwithin(lines, shapely.points(xy), tolerance)


@reusing_freed_memory
def mesh_within_boundary(xyz, boundary_polygon, *, filter: str = "centroid", material=1,
                         progress: Optional[Progress] = None, crs: Optional[str] = None,
                         z_is_depth: bool = True, engine: str = "auto", numbering: str = "bandwidth",
                         shoreline: Optional[Shoreline] = None,
                         breaklines: Optional[Sequence[np.ndarray]] = None) -> Mesh:
    """Steps 4 to 6 inside a given boundary: ``xyz (n, 3)`` and a shapely (Multi)Polygon.

    Nodes outside the polygon are dropped; nodes on its rings (to within 1e-9 of the extent)
    are the boundary nodes for the ``"boundary-nodes"`` filter. ``shoreline`` and
    ``breaklines`` as in :func:`generate_mesh`.
    """
    _check_choices(None, filter, material, numbering)
    progress = as_progress(progress)
    if boundary_polygon is None or shapely.is_empty(boundary_polygon):
        raise ValueError("the boundary polygon is empty; give a polygon round the nodes")
    if not shapely.is_valid(boundary_polygon):
        reason = shapely.is_valid_reason(boundary_polygon)
        raise ValueError(f"the boundary polygon is not valid ({reason}); fix it, e.g. with 'Fix geometries'")
    if shapely.area(boundary_polygon) <= 0:
        raise ValueError("the boundary polygon has no area; give a polygon round the nodes")
    scatter = sc.read_scatter_set(xyz, crs=crs)
    inputs = scatter.xyz.shape[0]
    scatter = _set_aside_on_land(scatter, shoreline, progress)
    if shoreline is not None and shoreline.given:
        boundary_polygon = shoreline.clip(boundary_polygon)
        if shapely.is_empty(boundary_polygon):
            raise ValueError("the boundary polygon is all land (outside WATER or inside LAND); check the layers")
    usable = scatter.usable
    xy = scatter.usable_xy
    extent = box_side(xy)
    tolerance = 1e-9 * max(extent, 1.0)
    shapely.prepare(boundary_polygon)
    inside = shapely.intersects_xy(boundary_polygon, xy[:, 0], xy[:, 1])
    on_ring = _rings_on_polygon(xy, boundary_polygon, tolerance)
    inside |= on_ring
    meshed = usable[inside]
    meshed = meshed[spatial_order(scatter.xyz[meshed, :2])]
    if meshed.size < 3:
        raise ValueError(
            f"only {meshed.size} node(s) lie inside the boundary polygon; check that the polygon "
            "and the points are in the same CRS and overlap"
        )
    sc.check_not_collinear(scatter.xyz[meshed, :2])
    progress.report(0.1, f"{meshed.size} nodes inside the boundary, {int((~inside).sum())} outside")
    outside = usable[~inside]
    scatter, meshed, edges = _with_breaklines(scatter, meshed, breaklines, engine) if breaklines else \
        (scatter, meshed, None)
    scatter, meshed, triangulation, _ = _triangulation(scatter, meshed, edges, engine, False)
    mxy = scatter.xyz[meshed, :2]
    progress.report(0.7, triangulation.describe())
    on_ring = _rings_on_polygon(mxy, boundary_polygon, tolerance)
    keep = filter_elements(mxy, triangulation.triangles, rule=filter,
                           boundary_polygon=boundary_polygon, boundary_mask=on_ring)
    with_shoreline = shoreline is not None and shoreline.given
    progress.report(0.97 if with_shoreline else 1.0, f"filter ({filter}): kept {int(keep.sum())} of {keep.size} triangles")
    more_dropped = []
    if with_shoreline:
        keep, more_dropped = _dry_elements_dropped(mxy, triangulation.triangles, keep, shoreline, progress.step(0.97, 1.0))
    # Outside nodes are reported through the scatter set's own list, so add them there.
    with_outside = sc.ScatterSet(
        xyz=scatter.xyz, usable=meshed,
        dropped=np.concatenate([scatter.dropped, outside]),
        dropped_reasons=scatter.dropped_reasons + (sc.OUTSIDE_BOUNDARY,) * outside.size,
        crs=crs,
    )
    return _assemble(with_outside, meshed, triangulation, keep, boundary_polygon, material, z_is_depth, numbering,
                     inputs=inputs, more_dropped=more_dropped)
