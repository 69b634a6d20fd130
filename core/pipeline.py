"""The CHETN-VI-47 pipeline: ``generate_mesh`` chains the six steps, and ``mesh_within_boundary``
runs steps 4 to 6 inside a boundary given by the caller."""

from __future__ import annotations

from typing import List, Optional, Sequence

import numpy as np
import shapely

from . import scatter as sc
from .boundary import BOUNDARY_METHODS, detect_boundary
from .filtering import FILTERS, filter_elements
from .mesh import Mesh, format_elements
from .progress import Progress, as_progress
from .topology import boundary_rings
from .triangulate import centre_of, triangulate


def _check_choices(boundary_method: Optional[str], rule: str, material) -> None:
    if boundary_method is not None and boundary_method not in BOUNDARY_METHODS:
        raise ValueError(
            f"unknown boundary method {boundary_method!r}; choose one of {', '.join(BOUNDARY_METHODS)}"
        )
    if rule not in FILTERS:
        raise ValueError(f"unknown filter {rule!r}; choose one of {', '.join(FILTERS)}")
    if np.ndim(material) == 0 and (int(material) != material or material < 1):
        raise ValueError(f"material must be an integer of at least 1, not {material!r}")


def _assemble(scatter: sc.ScatterSet, meshed: np.ndarray, triangles_local: np.ndarray,
              extra_dropped: Sequence[tuple], boundary, rings_local, material) -> Mesh:
    """Map step results on the ``meshed`` subset back to input indices and build the Mesh.

    ``extra_dropped``: ``(local indices, reason)`` pairs; every meshed node that is in no
    triangle and not listed there is dropped as in no element.
    """
    n = scatter.xyz.shape[0]
    triangles = meshed[triangles_local]
    dropped: List[np.ndarray] = [scatter.dropped]
    reasons: List[str] = list(scatter.dropped_reasons)
    accounted = np.zeros(meshed.size, dtype=bool)
    accounted[triangles_local.ravel()] = True
    for local, reason in extra_dropped:
        local = local[~accounted[local]]
        accounted[local] = True
        dropped.append(meshed[local])
        reasons.extend([reason] * local.size)
    orphans = np.flatnonzero(~accounted)
    dropped.append(meshed[orphans])
    reasons.extend([sc.NO_ELEMENT] * orphans.size)
    all_dropped = np.concatenate(dropped).astype(np.int64)
    order = np.argsort(all_dropped, kind="stable")
    element_ids, materials = format_elements(triangles, material)
    in_mesh = np.zeros(n, dtype=bool)
    in_mesh[triangles.ravel()] = True
    assert in_mesh.sum() + all_dropped.size == n, "every node is meshed or dropped"
    return Mesh(
        nodes=scatter.xyz,
        triangles=triangles,
        boundary=boundary,
        boundary_rings=tuple(meshed[r] for r in rings_local),
        dropped=all_dropped[order],
        dropped_reasons=tuple(reasons[i] for i in order),
        element_ids=element_ids,
        materials=materials,
        crs=scatter.crs,
    )


def generate_mesh(xyz, *, boundary_method: str = "adaptive", filter: str = "centroid",
                  material=1, progress: Optional[Progress] = None,
                  crs: Optional[str] = None, tightness: float = 1.0) -> Mesh:
    """The whole AutoMesh method on ``xyz (n, 3)``: scatter set, boundary, Delaunay, filter.

    ``filter`` is ``"centroid"`` (keep elements whose centroid is inside the boundary) or
    ``"boundary-nodes"`` (the paper's rule: delete elements with three boundary nodes).
    ``boundary_method`` is ``"adaptive"`` (default: islands, separate water bodies, local
    spacing) or ``"chetn"`` (the paper's tracing); ``tightness`` tunes ``"adaptive"``.
    """
    _check_choices(boundary_method, filter, material)
    progress = as_progress(progress)
    scatter = sc.read_scatter_set(xyz, crs=crs)
    progress.report(0.02, f"scatter set: {scatter.usable.size} usable nodes, {scatter.dropped.size} set aside")
    meshed = scatter.usable
    xy = scatter.xyz[meshed, :2]
    local = xy - centre_of(xy)
    if boundary_method == "chetn":
        found = detect_boundary(local, boundary_method, progress.step(0.02, 0.7), polygon_xy=xy)
        progress.report(0.7, f"boundary: {found.nodes.size} boundary nodes")
        triangulation = triangulate(xy)
        progress.report(0.9, f"triangulation: {triangulation.triangles.shape[0]} triangles")
    else:
        # Methods that carve the triangulation get it first, so Delaunay runs once.
        triangulation = triangulate(xy)
        progress.report(0.5, f"triangulation: {triangulation.triangles.shape[0]} triangles")
        found = detect_boundary(local, boundary_method, progress.step(0.5, 0.9),
                                triangles=triangulation.triangles, neighbours=triangulation.neighbours,
                                tightness=tightness, polygon_xy=xy)
        progress.report(0.9, f"boundary: {found.nodes.size} boundary nodes in {len(found.rings)} rings")
    boundary = found
    if found.kept is not None:
        # The carved triangles are exactly those whose centroid is inside; the paper's rule then
        # also deletes those of them whose three nodes are boundary nodes.
        keep = found.kept.copy()
        if filter == "boundary-nodes":
            keep &= ~found.node_mask(xy.shape[0])[triangulation.triangles].all(axis=1)
    else:
        keep = filter_elements(xy, triangulation.triangles, rule=filter,
                               boundary_polygon=boundary.polygon,
                               boundary_mask=found.node_mask(xy.shape[0]))
    progress.report(1.0, f"filter ({filter}): kept {int(keep.sum())} of {keep.size} triangles")
    return _assemble(
        scatter, meshed, triangulation.triangles[keep],
        [(triangulation.left_out, sc.COINCIDENT), (triangulation.degenerate, sc.DEGENERATE)],
        boundary.polygon, found.rings, material,
    )


def _rings_on_polygon(xy: np.ndarray, polygon, tolerance: float) -> np.ndarray:
    """``(n,) bool``: nodes on the polygon's rings (within ``tolerance``)."""
    lines = shapely.boundary(polygon)
    return shapely.dwithin(lines, shapely.points(xy), tolerance)


def mesh_within_boundary(xyz, boundary_polygon, *, filter: str = "centroid", material=1,
                         progress: Optional[Progress] = None, crs: Optional[str] = None) -> Mesh:
    """Steps 4 to 6 inside a given boundary: ``xyz (n, 3)`` and a shapely (Multi)Polygon.

    Nodes outside the polygon are dropped; nodes on its rings (to within 1e-9 of the extent)
    are the boundary nodes for the ``"boundary-nodes"`` filter.
    """
    _check_choices(None, filter, material)
    progress = as_progress(progress)
    if boundary_polygon is None or shapely.is_empty(boundary_polygon):
        raise ValueError("the boundary polygon is empty; give a polygon round the nodes")
    if not shapely.is_valid(boundary_polygon):
        reason = shapely.is_valid_reason(boundary_polygon)
        raise ValueError(f"the boundary polygon is not valid ({reason}); fix it, e.g. with 'Fix geometries'")
    if shapely.area(boundary_polygon) <= 0:
        raise ValueError("the boundary polygon has no area; give a polygon round the nodes")
    scatter = sc.read_scatter_set(xyz, crs=crs)
    usable = scatter.usable
    xy = scatter.xyz[usable, :2]
    extent = float(np.ptp(xy, axis=0).max())
    tolerance = 1e-9 * max(extent, 1.0)
    shapely.prepare(boundary_polygon)
    inside = shapely.intersects_xy(boundary_polygon, xy[:, 0], xy[:, 1])
    on_ring = _rings_on_polygon(xy, boundary_polygon, tolerance)
    inside |= on_ring
    meshed = usable[inside]
    if meshed.size < 3:
        raise ValueError(
            f"only {meshed.size} node(s) lie inside the boundary polygon; check that the polygon "
            "and the points are in the same CRS and overlap"
        )
    sc.check_not_collinear(scatter.xyz[meshed, :2])
    progress.report(0.1, f"{meshed.size} nodes inside the boundary, {int((~inside).sum())} outside")
    mxy = scatter.xyz[meshed, :2]
    triangulation = triangulate(mxy)
    progress.report(0.7, f"triangulation: {triangulation.triangles.shape[0]} triangles")
    keep = filter_elements(mxy, triangulation.triangles, rule=filter,
                           boundary_polygon=boundary_polygon, boundary_mask=on_ring[inside])
    progress.report(1.0, f"filter ({filter}): kept {int(keep.sum())} of {keep.size} triangles")
    outside = scatter.usable[~inside]
    # Outside nodes are reported through the scatter set's own list, so add them there.
    scatter_with_outside = sc.ScatterSet(
        xyz=scatter.xyz, usable=meshed,
        dropped=np.concatenate([scatter.dropped, outside]),
        dropped_reasons=scatter.dropped_reasons + (sc.OUTSIDE_BOUNDARY,) * outside.size,
        crs=crs, units=scatter.units,
    )
    kept = triangulation.triangles[keep]
    return _assemble(
        scatter_with_outside, meshed, kept,
        [(triangulation.left_out, sc.COINCIDENT), (triangulation.degenerate, sc.DEGENERATE)],
        boundary_polygon, boundary_rings(mxy, kept), material,
    )
