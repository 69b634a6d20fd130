"""The water the user has: a shoreline as the mesh's edge, data gaps that are no islands, depths
from every source (issue 31), on the synthetic cases of tools/charts.py.

    .venv/bin/python bench/bench_shore.py [--pictures docs/images]

Tables:
  shoreline   NODES=1 with LAND: the quality mesh of the soundings' outline cut by the shoreline
              (as before) beside the mesh of the water of the shoreline inside the model area
              (the default one, reaching five elements from the soundings, and the chart's
              sheet given as EXTENT): share of the mesh edge on the shore or the model area's
              open-sea edge, share of the model area's water meshed, mesh area off that water,
              holes that are not land, depth sources and the farthest node from any data
  land        NODES=0 with LAND: elements more than 1% on land, beside the same mesh before
              that check
  gaps        a survey with gaps, no shoreline, at a constant ELEMENT_SIZE: median edge against
              the size asked, holes the quality mesh keeps, soundings inside the mesh dropped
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

import charts  # noqa: E402
from bench_fidelity import domain_of  # noqa: E402
from report import Table, add_write_option  # noqa: E402

from automesh.core import generate_mesh  # noqa: E402
from automesh.core.mesh import DEPTH_SOURCE_NAMES  # noqa: E402
from automesh.core.remesh import QualityOptions, quality_mesh  # noqa: E402
from automesh.core.shoreline import DRY_SHARE, REACH_ELEMENTS, Shoreline, model_water  # noqa: E402

END_TOLERANCE = 0.1  # element sizes: a boundary edge lies on a line when both its ends are this near it
CHORD_TOLERANCE = 0.2  # and its middle is nearer than this share of its length (a chord of a curve, as
# the ring resampling bounds a chord across a corner)


def ring_segments(mesh) -> np.ndarray:
    """``(s, 2, 2)``: the ends of the mesh's boundary edges."""
    xy = mesh.nodes[:, :2]
    return np.concatenate([np.stack([xy[ring], xy[np.roll(ring, -1)]], axis=1) for ring in mesh.rings])


def on_lines(ends: np.ndarray, lines, size: float) -> np.ndarray:
    """``(s,) bool``: the edges ``ends (s, 2, 2)`` that lie on ``lines`` (see END_TOLERANCE)."""
    length = np.hypot(*(ends[:, 1] - ends[:, 0]).T)
    near = [shapely.distance(lines, shapely.points(points)) for points in (ends[:, 0], ends[:, 1], ends.mean(axis=1))]
    return (near[0] <= END_TOLERANCE * size) & (near[1] <= END_TOLERANCE * size) & (near[2] <= CHORD_TOLERANCE * length)


def shoreline_measures(mesh, water, shore, size: float) -> dict:
    """What the shoreline table reports of ``mesh`` against the model area's ``water`` and the
    ``shore`` lines."""
    domain = domain_of(mesh.nodes[:, :2], mesh.triangles)
    ends = ring_segments(mesh)
    length = np.hypot(*(ends[:, 1] - ends[:, 0]).T)
    on_edge = on_lines(ends, shapely.union(shapely.boundary(water), shore), size)
    holes = [shapely.Polygon(ring) for part in getattr(domain, "geoms", [domain]) for ring in part.interiors]
    dry = shapely.difference(shapely.envelope(water).buffer(10 * size), water)
    not_land = sum(1 for hole in holes if shapely.area(shapely.intersection(hole, dry)) < 0.5 * hole.area)
    source, distance = mesh.sources()
    kinds = ", ".join(f"{DEPTH_SOURCE_NAMES[k]} {int((source == k).sum()):,}" for k in np.unique(source))
    return {"edge": 100.0 * length[on_edge].sum() / length.sum(),
            "meshed": 100.0 * shapely.area(shapely.intersection(domain, water)) / water.area,
            "off": 100.0 * shapely.area(shapely.difference(domain, water)) / water.area,
            "holes": f"{not_land} of {len(holes)}", "sources": kinds, "far": float(np.nanmax(distance))}


def shoreline_table(pictures: Path, write: bool) -> None:
    with Table("shore/shoreline", write) as out:
        out(f"Edge: share of the mesh's boundary edges on the shore or the model area's open-sea edge (both ends "
            f"within {END_TOLERANCE:g} element of it, the middle within {CHORD_TOLERANCE:g} of the edge's length); water: "
            "the model area's water of the shoreline; off: mesh area outside it (% of it); holes: holes of the mesh "
            "that are not land, of all its holes.")
        out()
        out("| case | mesh | elements | edge on shore or open sea | water meshed | off | holes not land | "
            "node depths from | farthest node from data | seconds |")
        out("|---|---|---:|---:|---:|---:|---:|---|---:|---:|")
        for name, make in (("chart", charts.chart), ("ship tracks", charts.ship_tracks)):
            case = make()
            options = QualityOptions(element_size=case.element_size)
            soundings = generate_mesh(case.xyz, shoreline=Shoreline(land=case.land))
            default = Shoreline(land=case.land)
            sheet = Shoreline(land=case.land, extent=shapely.envelope(case.water))
            reach = REACH_ELEMENTS * case.element_size
            runs = (("outline cut by LAND (before)", None, model_water(soundings.boundary, default, reach)[0]),
                    ("model area: the soundings' reach", default, model_water(soundings.boundary, default, reach)[0]),
                    ("model area: EXTENT (the sheet)", sheet, case.water))
            for label, shoreline, water in runs:
                start = time.perf_counter()
                mesh = quality_mesh(soundings, options=options, shoreline=shoreline)
                seconds = time.perf_counter() - start
                got = shoreline_measures(mesh, water, shapely.boundary(case.land), case.element_size)
                out(f"| {name} | {label} | {mesh.triangles.shape[0]:,} | {got['edge']:.1f}% | {got['meshed']:.1f}% | "
                    f"{got['off']:.2f}% | {got['holes']} | {got['sources']} | {got['far']:,.0f} m | {seconds:.1f} |")
                if pictures and name == "chart" and shoreline is not sheet:
                    picture(case, mesh, pictures / f"shore_chart_{'before' if shoreline is None else 'after'}.png",
                            label)


def land_table(write: bool) -> None:
    with Table("shore/land", write) as out:
        out(f"| case | elements | more than {100 * DRY_SHARE:g}% on land before the check | after | "
            "nodes dropped as crossing land |")
        out("|---|---:|---:|---:|---:|")
        for name, make in (("chart", charts.chart), ("ship tracks", charts.ship_tracks)):
            case = make()
            shoreline = Shoreline(land=case.land)
            mesh = generate_mesh(case.xyz, shoreline=shoreline)
            crossing = sum(reason.startswith("its elements crossed land") for reason in mesh.dropped_reasons)
            # The elements the check dropped are those of the same Delaunay without it: count them again.
            share = shoreline.dry_shares(mesh.nodes[mesh.triangles][:, :, :2])
            before = _dry_before_check(case.xyz, shoreline)
            out(f"| {name} | {mesh.triangles.shape[0]:,} | {before:,} | {int((share > DRY_SHARE).sum()):,} | "
                f"{crossing:,} |")


def _dry_before_check(xyz: np.ndarray, shoreline: Shoreline) -> int:
    """How many elements of the NODES=0 mesh are more than DRY_SHARE on land without its check."""
    import automesh.core.pipeline as pipeline

    original = pipeline._dry_elements_dropped
    pipeline._dry_elements_dropped = lambda xy, triangles, keep, *rest: (keep, [])
    try:
        mesh = generate_mesh(xyz, shoreline=shoreline)
    finally:
        pipeline._dry_elements_dropped = original
    return int((shoreline.dry_shares(mesh.nodes[mesh.triangles][:, :, :2]) > DRY_SHARE).sum())


GAP_SIZES = (60.0, 100.0, 150.0)  # ELEMENT_SIZE of the survey with gaps: 3, 5 and 7.5 sounding spacings


def gaps_table(write: bool) -> None:
    case = charts.survey_with_gaps()
    soundings = generate_mesh(case.xyz)
    with Table("shore/gaps", write) as out:
        out(f"A {case.xyz.shape[0]:,}-sounding survey at 20 m with forty gaps of 60-200 m; the soundings mesh has "
            f"{len(soundings.rings) - 1} holes.")
        out()
        out("| ELEMENT_SIZE | median edge | ratio | 10th percentile | holes kept | elements | "
            "soundings inside the mesh dropped |")
        out("|---:|---:|---:|---:|---:|---:|---:|")
        for size in GAP_SIZES:
            mesh = quality_mesh(soundings, options=QualityOptions(element_size=size))
            xy = mesh.nodes[:, :2]
            edges = np.hypot(*(xy[mesh.triangles[:, [1, 2, 0]]] - xy[mesh.triangles]).reshape(-1, 2).T)
            domain = domain_of(xy, mesh.triangles)
            inside = int(shapely.contains_xy(domain, mesh.dropped_xyz[:, 0], mesh.dropped_xyz[:, 1]).sum()) \
                if mesh.dropped_rows.size else 0
            out(f"| {size:g} m | {np.median(edges):.1f} m | {np.median(edges) / size:.2f} | "
                f"{np.percentile(edges, 10) / size:.2f} | {len(mesh.rings) - 1} | {mesh.triangles.shape[0]:,} | "
                f"{inside} |")


def picture(case, mesh, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import shapely.plotting

    xy = mesh.nodes[:, :2]
    figure, axes = plt.subplots(figsize=(8, 6.4))
    shapely.plotting.plot_polygon(shapely.intersection(case.land, shapely.envelope(case.water).buffer(300)), ax=axes,
                                  add_points=False, facecolor="#e8dcb5", edgecolor="#8a7a50", linewidth=0.5)
    axes.triplot(xy[:, 0], xy[:, 1], mesh.triangles, linewidth=0.2, color="#3b6ea5")
    axes.plot(case.xyz[:, 0], case.xyz[:, 1], ".", markersize=1.0, color="#c0392b")
    axes.set_title(title + f": {mesh.triangles.shape[0]:,} elements", fontsize=10)
    axes.set_aspect("equal")
    axes.set_axis_off()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(figure)
    print(f"(picture: {path})", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pictures", type=Path, default=None, help="folder for the before/after pictures")
    add_write_option(parser)
    arguments = parser.parse_args()
    shoreline_table(arguments.pictures, arguments.write)
    land_table(arguments.write)
    gaps_table(arguments.write)


if __name__ == "__main__":
    main()
