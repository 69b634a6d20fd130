"""How well each boundary method fits the water, on real human meshes and synthetic sets.

    .venv/bin/python bench/bench_fidelity.py [--pictures docs/images] [--cases a,b] [--methods a,b]

Cases: the human meshes in ../shared/data/real (their nodes are the scatter set; the truth is
the union of the human mesh's triangles), the synthetic sets of bench/synthetic.py (truth: their
water polygon), and the Coos Bay soundings (no true outline: counts, time, a picture, and the
mesh area over land, where it lies beyond the estuary's model grid). Metrics:

  iou      area(mesh domain & truth) / area(mesh domain | truth)
  web      area of the mesh outside the truth / truth area
  miss     truth area not meshed / truth area
  dropped  input nodes in no element
  islands  islands left open / islands in the truth (open: less than half its area meshed)
  bowties  nodes where two parts of the mesh touch at one point
  s        seconds for the whole mesh (Delaunay included)
  over land  (Coos Bay) km² of mesh further than 1.5 grid spacings from every node of the
           model grid (tools/realdata.coos_bay_land_judge)

Prints one Markdown table per case and writes it into docs/benchmarks.md (``--no-write``: print
only; with ``--methods`` nothing is written).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import shapely

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "tools"))

import realdata  # noqa: E402
import synthetic  # noqa: E402
from machine import machine_line  # noqa: E402
from report import Table, add_write_option  # noqa: E402

from automesh.core import generate_mesh, mesh_within_boundary  # noqa: E402
from automesh.core.scatter import read_scatter_set  # noqa: E402
from automesh.core.topology import boundary_edges  # noqa: E402
from automesh.core.triangulate import triangulate  # noqa: E402


def edge_length_filter(xyz: np.ndarray, factor: float = 2.0):
    """The alpha-shape-like peer: Delaunay, then drop triangles whose longest edge exceeds
    ``factor`` times the median Delaunay edge length (one global length)."""
    scatter = read_scatter_set(xyz)
    xy = scatter.usable_xy
    tri = triangulate(xy).triangles
    p = xy[tri]
    lengths = np.hypot(*(np.roll(p, -1, axis=1) - p).transpose(2, 0, 1))
    keep = lengths.max(axis=1) <= factor * np.median(lengths)
    triangles = scatter.usable[tri[keep]]
    used = np.unique(triangles)
    return triangles, xyz.shape[0] - used.size


def concave(ratio: float):
    def run(xyz):
        polygon = shapely.concave_hull(shapely.multipoints(xyz[:, :2]), ratio=ratio)
        mesh = mesh_within_boundary(xyz, polygon)
        return mesh.node_rows[mesh.triangles], mesh.dropped_rows.size
    return run


def via_generate(**options):
    def run(xyz):
        mesh = generate_mesh(xyz, **options)
        return mesh.node_rows[mesh.triangles], mesh.dropped_rows.size
    return run


METHODS = {
    "adaptive (default)": via_generate(boundary_method="adaptive"),
    "CHETN-VI-47, boundary-node filter": via_generate(boundary_method="chetn", filter="boundary-nodes"),
    "CHETN-VI-47, centroid filter": via_generate(boundary_method="chetn", filter="centroid"),
    "GEOS concave hull 0.05 + centroid": concave(0.05),
    "GEOS concave hull 0.2 + centroid": concave(0.2),
    "edge length <= 2 x median": edge_length_filter,
}


def domain_of(xy: np.ndarray, triangles: np.ndarray):
    polygons = shapely.polygons(xy[triangles])
    polygons = polygons[shapely.area(polygons) > 0]
    try:
        return shapely.coverage_union_all(polygons)
    except shapely.errors.GEOSException:
        return shapely.union_all(polygons)


def bow_ties(triangles: np.ndarray, n: int) -> int:
    edges = boundary_edges(triangles)
    degree = np.bincount(edges.ravel(), minlength=n)
    return int((degree > 2).sum())


def holes_of(polygon):
    return [shapely.Polygon(ring.coords) for part in getattr(polygon, "geoms", [polygon]) for ring in part.interiors]


def score(xy, triangles, truth):
    domain = domain_of(xy, triangles)
    inter = shapely.area(shapely.intersection(domain, truth))
    union = shapely.area(shapely.union(domain, truth))
    holes = holes_of(truth)
    opened = sum(shapely.area(shapely.intersection(hole, domain)) < 0.5 * hole.area for hole in holes)
    return {
        "iou": inter / union,
        "web": shapely.area(shapely.difference(domain, truth)) / truth.area,
        "miss": shapely.area(shapely.difference(truth, domain)) / truth.area,
        "islands": f"{opened}/{len(holes)}",
    }, domain


def real_cases():
    for label, xyz, triangles in realdata.human_meshes():
        yield label, xyz, domain_of(xyz[:, :2], triangles)


def synthetic_cases():
    for label, make in synthetic.CASES.items():
        xyz, truth = make()
        yield label, xyz, truth


def coos_cases():
    for label, xyz in realdata.coos_bay_sets():
        yield label, xyz, None, realdata.coos_bay_land_judge(realdata.COOS_CRS[label])


def picture(path: Path, label: str, xy, triangles, truth, domain, what: str = "adaptive mesh") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import shapely.plotting as splot

    fig, ax = plt.subplots(figsize=(11, 8))
    ax.triplot(xy[:, 0], xy[:, 1], triangles, linewidth=0.12, color="0.35")
    if truth is not None:
        web = shapely.difference(domain, truth)
        miss = shapely.difference(truth, domain)
        for geometry, colour in ((web, "#e31a1c"), (miss, "#1f78b4")):
            if not geometry.is_empty:
                splot.plot_polygon(geometry, ax=ax, add_points=False, facecolor=colour, edgecolor=colour,
                                   linewidth=0.6, alpha=0.8)
        splot.plot_polygon(truth, ax=ax, add_points=False, facecolor="none", edgecolor="black", linewidth=0.5)
        ax.set_title(f"{label}: {what} (grey) over the true outline (black); web red, missed blue",
                     fontsize=10)
    else:
        ax.set_title(f"{label}: {what}", fontsize=10)
    ax.set_aspect("equal")
    ax.set_axis_off()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def case_table(out, label: str, xyz, truth, over_land, methods: dict, pictures) -> None:
    """One case's table: a row per method."""
    out(f"**{label}** ({xyz.shape[0]:,} nodes)\n")
    if truth is not None:
        out("| method | iou | web | miss | dropped | islands open | bow-ties | s |")
        out("|---|---:|---:|---:|---:|---:|---:|---:|")
    else:
        out("| method | elements | rings | over land km² | dropped | bow-ties | s |")
        out("|---|---:|---:|---:|---:|---:|---:|")
    for name, run in methods.items():
        started = time.perf_counter()
        triangles, dropped = run(xyz)
        seconds = time.perf_counter() - started
        ties = bow_ties(triangles, xyz.shape[0])
        if truth is not None:
            metrics, domain = score(xyz[:, :2], triangles, truth)
            out(f"| {name} | {metrics['iou']:.4f} | {metrics['web']:.4f} | {metrics['miss']:.4f} | {dropped} | "
                f"{metrics['islands']} | {ties} | {seconds:.2f} |")
        else:
            domain = domain_of(xyz[:, :2], triangles)
            rings = sum(1 + len(part.interiors) for part in getattr(domain, "geoms", [domain]))
            land = f"{over_land(xyz[:, :2], triangles) / 1e6:.4f}" if over_land else "n/a"
            out(f"| {name} | {triangles.shape[0]:,} | {rings} | {land} | {dropped} | {ties} | {seconds:.2f} |")
        if pictures and name.startswith("adaptive"):
            slug = "".join(c if c.isalnum() else "_" for c in label.lower()).strip("_")
            picture(pictures / f"{slug}.png", label, xyz[:, :2], triangles, truth, domain)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pictures", type=Path, help="folder for a PNG of the default mesh of each case")
    parser.add_argument("--cases", help="comma-separated words that case labels must contain")
    parser.add_argument("--methods", help="comma-separated words that method names must contain")
    add_write_option(parser)
    args = parser.parse_args()
    methods = {k: v for k, v in METHODS.items()
               if not args.methods or any(w.lower() in k.lower() for w in args.methods.split(","))}
    print(f"Machine: {machine_line()}")
    cases = ((*case, None) for case in (*real_cases(), *synthetic_cases()))
    for label, xyz, truth, over_land in (*cases, *coos_cases()):
        if args.cases and not any(w.lower() in label.lower() for w in args.cases.split(",")):
            continue
        with Table(f"fidelity/{label}", write=args.write and not args.methods) as out:
            case_table(out, label, xyz, truth, over_land, methods, args.pictures)
    return 0


if __name__ == "__main__":
    sys.exit(main())
