"""The adaptive boundary on what breaks nodes-only boundaries: survey lines oblique to a shore,
narrow rivers, fjord inlets, archipelagos, a barrier island; and the real meshes.

    .venv/bin/python bench/bench_robustness.py [--pictures docs/images] [--cases substring] [--sweep]

``--sweep``: only the sweep of river cross-section surveys instead (rivers 60, 150 and 300 m
wide; sections 10 to 200 m apart; a sounding every 1 to 10 m; at least 2 soundings between
sections and 6 across the river): iou, web, miss and dropped per configuration.

Columns (one default setting for every case):
  iou, web, miss  against the true water (web and miss as shares of its area)
  bridges         webbed elements joining water that is far apart by water: two of its nodes
                  more than BRIDGE_DETOUR times further apart through the true water (along the
                  edges of the truth's own mesh) than straight (barrier islands, spits, levees);
                  a node on none of the truth's triangles (survey noise past a synthetic outline)
                  has no distance through the water, and its pairs are not judged
  big repairs     elements the repairs kept again whose size (the side of the equilateral
                  triangle of their area) is over three times the spacing of their nodes' neighbours
  islands         islands wider than two local element sizes left open / all of them
  dropped         nodes in no element (share of all)
  s               seconds for the whole mesh
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tools"))

import realdata  # noqa: E402
import synthetic  # noqa: E402
from bench_fidelity import domain_of, picture, score  # noqa: E402
from machine import machine_line  # noqa: E402
from report import Table, add_write_option  # noqa: E402

from automesh.core import generate_mesh  # noqa: E402
from automesh.core.boundary.adaptive import carve  # noqa: E402
from automesh.core.scatter import read_scatter_set  # noqa: E402
from automesh.core.topology import signed_areas, unique_edges  # noqa: E402
from automesh.core.triangulate import triangulate  # noqa: E402

BRIDGE_DETOUR = 3.0
BIG_REPAIR = 3.0
ON_RING = 0.01  # m: a node this close to a hole's ring is on it (the synthetic cases round to 1 mm)


def truth_mesh(xy: np.ndarray, truth, triangles=None) -> np.ndarray:
    """The truth's own triangles over the nodes: a human mesh's, or the Delaunay triangles of
    the nodes whose centroid is in the true water."""
    if triangles is not None:
        return triangles
    tri = triangulate(xy).triangles
    centroid = xy[tri].mean(axis=1)
    shapely.prepare(truth)
    return tri[shapely.contains_xy(truth, centroid[:, 0], centroid[:, 1])]


def bridges(xy: np.ndarray, triangles: np.ndarray, truth, truth_triangles: np.ndarray) -> int:
    """Web elements (centroid outside the truth) two of whose nodes are more than BRIDGE_DETOUR
    times further apart through the truth's mesh than straight. Only pairs of nodes on the
    truth's mesh are judged: the others have no path through the water (the slivers between
    the noisy soundings of a survey's end section, half outside its outline, are no bridges)."""
    centroid = xy[triangles].mean(axis=1)
    shapely.prepare(truth)
    web = triangles[~shapely.contains_xy(truth, centroid[:, 0], centroid[:, 1])]
    if web.shape[0] == 0:
        return 0
    edges = unique_edges(truth_triangles)
    length = np.hypot(*(xy[edges[:, 0]] - xy[edges[:, 1]]).T)
    graph = coo_matrix((np.concatenate([length, length]), (np.concatenate([edges[:, 0], edges[:, 1]]),
                                                          np.concatenate([edges[:, 1], edges[:, 0]]))),
                       shape=(xy.shape[0], xy.shape[0])).tocsr()
    pairs = np.concatenate([web[:, [0, 1]], web[:, [1, 2]], web[:, [2, 0]]])
    straight = np.hypot(*(xy[pairs[:, 0]] - xy[pairs[:, 1]]).T)
    on_truth = np.bincount(truth_triangles.ravel(), minlength=xy.shape[0]) > 0
    sources, inverse = np.unique(pairs[:, 0], return_inverse=True)
    far = np.zeros(pairs.shape[0], dtype=bool)
    for lo in range(0, sources.size, 256):
        chunk = sources[lo:lo + 256]
        limit = BRIDGE_DETOUR * float(straight.max())
        distance = dijkstra(graph, indices=chunk, limit=limit)
        rows = np.flatnonzero((inverse >= lo) & (inverse < lo + chunk.size))
        along = distance[inverse[rows] - lo, pairs[rows, 1]]
        far[rows] = (along > BRIDGE_DETOUR * straight[rows]) & on_truth[pairs[rows, 0]] & on_truth[pairs[rows, 1]]
    per_element = far.reshape(3, -1).any(axis=0)
    return int(per_element.sum())


def big_repairs(xyz: np.ndarray) -> int:
    """Elements the repairs kept again whose size is over BIG_REPAIR times the spacing of their
    nodes' neighbours (the median spacing of each node's 8 nearest nodes)."""
    scatter = read_scatter_set(xyz)
    xy = scatter.usable_xy
    tri = triangulate(xy)
    carving = carve(xy - xy.mean(axis=0), tri.triangles, neighbours=tri.neighbours)
    spacing = carving.spacing.spacing
    _, near = cKDTree(xy).query(xy, k=9)
    around = np.median(spacing[near[:, 1:]], axis=1)
    repaired = tri.triangles[carving.repaired]
    if repaired.shape[0] == 0:
        return 0
    size = np.sqrt(4.0 * np.abs(signed_areas(xy, repaired)) / np.sqrt(3.0))  # the side of the equilateral triangle of its area
    return int((size > BIG_REPAIR * around[repaired].max(axis=1)).sum())


def wide_islands(truth, xy: np.ndarray) -> list:
    """The holes of ``truth`` wider than two local element sizes: the median distance along the
    hole's ring between the nodes on it (within ON_RING of it). A human mesh's ring vertices are
    its nodes; a synthetic polygon's vertices are denser than its shore nodes, and their distance
    to the nearest nodes understated the element size (it stands in where fewer than three
    nodes are on a ring)."""
    tree = None  # only for rings with fewer than three nodes on them
    out = []
    for part in getattr(truth, "geoms", [truth]):
        for ring in part.interiors:
            hole = shapely.Polygon(ring.coords)
            west, south, east, north = hole.bounds
            near = np.flatnonzero((xy[:, 0] >= west - ON_RING) & (xy[:, 0] <= east + ON_RING)
                                  & (xy[:, 1] >= south - ON_RING) & (xy[:, 1] <= north + ON_RING))
            on = near[shapely.distance(ring, shapely.points(xy[near])) < ON_RING]
            if on.size >= 3:
                where = np.sort(shapely.line_locate_point(ring, shapely.points(xy[on])))
                gap = float(np.median(np.diff(np.append(where, where[0] + ring.length))))
            else:
                if tree is None:
                    tree = cKDTree(xy)
                gap = float(np.median(tree.query(np.asarray(ring.coords), k=2)[0][:, 1]))
            if not hole.buffer(-gap).is_empty:
                out.append(hole)
    return out


def cases(wanted: str):
    for label, make in synthetic.ROBUSTNESS_CASES.items():
        if wanted in label:
            xyz, truth = make()
            yield label, xyz, truth, None
    for label, xyz, triangles in realdata.human_meshes():
        if wanted in label:
            yield label, xyz, domain_of(xyz[:, :2], triangles), triangles


SWEEP_WIDTHS, SWEEP_SECTIONS, SWEEP_SOUNDINGS = (60, 150, 300), (10, 25, 50, 100, 200), (1, 2, 5, 10)


def sweep(out) -> None:
    """The table of the river cross-section sweep (see the module docstring)."""
    out("| width m | sections m | soundings m | soundings between sections | nodes | iou | web | miss | dropped |")
    out("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    below = total = 0
    for width in SWEEP_WIDTHS:
        for section in SWEEP_SECTIONS:
            for along in SWEEP_SOUNDINGS:
                if section / along < 2 or width / along < 6:
                    continue
                xyz, truth = synthetic.river_sections(float(section), float(along), float(width))
                mesh = generate_mesh(xyz)
                metrics, _ = score(mesh.nodes[:, :2], mesh.triangles, truth)
                total += 1
                below += metrics["iou"] < 0.99
                out(f"| {width} | {section} | {along} | {section / along:g} | {xyz.shape[0]:,} | {metrics['iou']:.4f} | "
                    f"{metrics['web']:.4f} | {metrics['miss']:.4f} | {mesh.dropped_rows.size} |")
    out(f"\n{below} of {total} configurations under iou 0.99")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pictures", type=Path)
    parser.add_argument("--cases", default="")
    parser.add_argument("--sweep", action="store_true", help="only the sweep of river cross-section surveys")
    add_write_option(parser)
    args = parser.parse_args()
    print(machine_line())
    if args.sweep:
        with Table("robustness/sweep", write=args.write) as out:
            sweep(out)
        return
    with Table("robustness", write=args.write and not args.cases) as out:
        out("| case | nodes | iou | web | miss | bridges | big repairs | islands | dropped | s |")
        out("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for label, xyz, truth, human in cases(args.cases):
            out(case_row(label, xyz, truth, human, args.pictures))


def case_row(label: str, xyz, truth, human, pictures) -> str:
    """One case's row of the table (and its picture)."""
    started = time.perf_counter()
    mesh = generate_mesh(xyz)
    seconds = time.perf_counter() - started
    xy, triangles = mesh.nodes[:, :2], mesh.triangles
    metrics, domain = score(xy, triangles, truth)
    rows = mesh.node_rows
    truth_tri = truth_mesh(xyz[:, :2], truth, human)
    bridge_count = bridges(xyz[:, :2], rows[triangles], truth, truth_tri)
    islands = wide_islands(truth, xyz[:, :2])
    opened = sum(shapely.area(shapely.intersection(h, domain)) < 0.5 * h.area for h in islands)
    if pictures:
        name = "robust_" + "".join(c if c.isalnum() else "_" for c in label.lower()).strip("_")
        picture(pictures / f"{name}.png", label, xy, triangles, truth, domain)
    return (f"| {label} | {xyz.shape[0]:,} | {metrics['iou']:.4f} | {metrics['web']:.4f} | {metrics['miss']:.4f} | "
            f"{bridge_count} | {big_repairs(xyz)} | {opened}/{len(islands)} | "
            f"{mesh.dropped_rows.size} ({100 * mesh.dropped_rows.size / xyz.shape[0]:.2f}%) | {seconds:.1f} |")


if __name__ == "__main__":
    main()
