"""Model-ready meshes (NODES=1): shape, size, grading, channels, fit and depths on real data.

    .venv/bin/python bench/bench_quality.py [--cases a,b] [--modes constant,data,depth] [--pictures docs/images]
    .venv/bin/python bench/bench_quality.py --speed 1000000
    .venv/bin/python bench/bench_quality.py --engine lattice  (the lattice engine's tables, beside)

Cases: the human meshes in ../shared/data/real (their nodes are the soundings) and the Coos Bay
grid and survey. Each is meshed as the plugin does: the nodes-as-soundings mesh first (its
boundary is the domain, its TIN the bed), then the quality mesh with the default options and
the size mode given (element size 0: chosen from the data). Columns:

  elements      of the quality mesh
  >=25          share of elements whose smallest angle is at least 25 degrees
  <10 (sharp)   elements under 10 degrees (of which at boundary corners sharper than 10)
  median        median smallest angle (degrees)
  edge          median edge (m); "size" the element size used
  graded        share of neighbouring elements whose sizes differ by at most the grading (25%)
  across        share of channel points (wider than 3 minimum sizes) with 3 elements across
  fit           largest distance of the mesh boundary from the detected one, in local elements
  out           share of the mesh's area outside the detected boundary (elements whose centroid is
                outside it, and the furthest such centroid from the shore in its element's size;
                elements in the islands smaller than four elements, meshed over and reported on
                purpose)
  rmse / p99    |sounding - mesh bed| at the soundings inside (m); "TIN" the same for a TIN of
                as many soundings as the quality mesh has nodes (random, seeded)
  s             seconds for the quality mesh (the soundings mesh not included)

--speed N: one quality mesh of about N elements of the largest case, in a process of its own,
with its time and peak memory (this process and the Gmsh worker).
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import shapely

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tools"))

import realdata  # noqa: E402
from machine import machine_line  # noqa: E402
from report import Table, add_write_option  # noqa: E402

from automesh.core import generate_mesh  # noqa: E402
from automesh.core.remesh import ENGINES, QualityOptions, chosen_sizes, data_spacing, quality_mesh  # noqa: E402
from automesh.core.remesh import report as rp  # noqa: E402
from automesh.core.triangulate import triangulate  # noqa: E402


def cases():
    """``(label, xyz (n, 3) in metres with depth down, human mesh triangles or None)``."""
    yield from realdata.human_meshes()
    for label, xyz in realdata.coos_bay_sets():
        yield label, xyz, None


def thinned_tin(xyz: np.ndarray, count: int):
    """A TIN of ``count`` soundings picked at random (seeded): what the nodes-as-soundings mesh
    would be with as many nodes as the quality mesh."""
    _, distinct = np.unique(xyz[:, :2], axis=0, return_index=True)
    pick = np.sort(np.random.default_rng(0).choice(distinct, size=min(count, distinct.size), replace=False))
    return SimpleNamespace(nodes=xyz[pick], triangles=triangulate(xyz[pick, :2]).triangles)


def peak_mb() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    worker = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(own, worker) / 1024.0


def measure(out, label: str, xyz: np.ndarray, mode: str, soundings_mesh, options: QualityOptions):
    started = time.perf_counter()
    mesh = quality_mesh(soundings_mesh, options=options)
    seconds = time.perf_counter() - started
    domain = soundings_mesh.boundary
    shape = rp.shape_report(mesh)
    size = rp.size_report(mesh, options.grading)
    _, min_size, _ = chosen_sizes(data_spacing(soundings_mesh.nodes[:, :2], soundings_mesh.triangles),
                                  float(shapely.area(domain)), options)
    channels = rp.channel_report(mesh, domain, min_size)
    fit = rp.fit_report(mesh, domain)
    depths = rp.depth_report(mesh, xyz, thinned_tin(xyz, mesh.nodes.shape[0]))
    out(f"| {mode} | {int(shape['elements']):,} | {100 * shape['share_25']:.2f}% | "
          f"{int(shape['under_10'])} ({int(shape['under_10_at_sharp_corners'])}) | {shape['median_angle']:.1f} | "
          f"{size['median_edge']:.1f} | {100 * size['graded_pairs']:.1f}% | {100 * channels['share_across']:.1f}% "
          f"({channels['p1_across']:.1f}) | "
          f"{fit['fit_max_elements']:.3f} | {100 * fit['area_outside']:.2f}% ({int(fit['elements_outside'])}, "
          f"{fit['outside_max_elements']:.2f}; {int(fit['elements_in_small_islands'])}) | "
          f"{depths['rmse']:.3f} / {depths['p99']:.3f} | "
          f"{depths['compare_rmse']:.3f} / {depths['compare_p99']:.3f} | {seconds:.1f} |")
    return mesh


def human_row(out, xyz: np.ndarray, triangles: np.ndarray) -> None:
    human = SimpleNamespace(nodes=xyz, triangles=triangles, rings=[])
    angles = rp.triangle_quality(xyz[:, :2], triangles)["min_angle"]
    edge = np.median(rp.edge_lengths(xyz[:, :2], triangles))
    out(f"| (human mesh) | {triangles.shape[0]:,} | {100 * (angles >= 25).mean():.2f}% | "
          f"{int((angles < 10).sum())} | "
          f"{np.median(angles):.1f} | {edge:.1f} | {100 * rp.size_report(human, 0.25)['graded_pairs']:.1f}% | | | | | | |")


def picture(path: Path, title: str, panels, window=None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(panels), figsize=(7 * len(panels), 8))
    for ax, (name, mesh) in zip(np.atleast_1d(axes), panels):
        xy = mesh.nodes[:, :2]
        ax.tripcolor(xy[:, 0], xy[:, 1], mesh.triangles, mesh.nodes[:, 2], cmap="viridis_r", shading="gouraud")
        ax.triplot(xy[:, 0], xy[:, 1], mesh.triangles, linewidth=0.15, color="black")
        if window is not None:
            ax.set_xlim(window[0], window[2])
            ax.set_ylim(window[1], window[3])
        ax.set_title(f"{name}: {mesh.triangles.shape[0]:,} elements", fontsize=10)
        ax.set_aspect("equal")
        ax.set_axis_off()
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def speed(elements: int, write: bool) -> int:
    label, xyz, _ = max(cases(), key=lambda case: case[1].shape[0])
    soundings_mesh = generate_mesh(xyz)
    area = float(shapely.area(soundings_mesh.boundary))
    size = float(np.sqrt(area / (elements * np.sqrt(3.0) / 4.0)))
    options = QualityOptions(element_size=size, min_size=size, max_size=size)
    before = peak_mb()
    started = time.perf_counter()
    mesh = quality_mesh(soundings_mesh, options=options)
    seconds = time.perf_counter() - started
    with Table(f"quality/speed-{elements}", write=write) as out:
        out("| case | element size | elements | nodes | s | peak MB (process, before) |")
        out("|---|---:|---:|---:|---:|---:|")
        out(f"| {label} | {size:.1f} m | {mesh.triangles.shape[0]:,} | {mesh.nodes.shape[0]:,} | {seconds:.1f} | "
            f"{peak_mb():,.0f} ({before:,.0f}) |")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", help="comma-separated words that case labels must contain")
    parser.add_argument("--modes", default="constant,data,depth")
    parser.add_argument("--pictures", type=Path, help="folder for the Coos Bay pictures")
    parser.add_argument("--speed", type=int, help="elements of the one speed run")
    parser.add_argument("--engine", default="gmsh", choices=ENGINES, help="the quality mesh's mesher")
    add_write_option(parser)
    args = parser.parse_args()
    if args.speed:
        return speed(args.speed, args.write)
    print(f"Machine: {machine_line()}")
    for label, xyz, human in cases():
        if args.cases and not any(w.lower() in label.lower() for w in args.cases.split(",")):
            continue
        soundings_mesh = generate_mesh(xyz)
        suffix = "" if args.engine == "gmsh" else f" ({args.engine} engine)"
        with Table(f"quality/{label}{suffix}", write=args.write and args.modes == "constant,data,depth") as out:
            out(f"**{label}** ({xyz.shape[0]:,} soundings; nodes-as-soundings mesh "
                f"{soundings_mesh.triangles.shape[0]:,} elements)\n")
            out("| size | elements | >=25 | <10 (sharp) | median | edge | graded | across | fit | out | rmse / p99 | "
                "TIN rmse / p99 | s |")
            out("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
            if human is not None:
                human_row(out, xyz, human)
            meshes = {mode: measure(out, label, xyz, mode, soundings_mesh,
                                    QualityOptions(size_mode=mode, engine=args.engine))
                      for mode in args.modes.split(",")}
        if args.pictures and "survey" in label and "constant" in meshes:
            panels = [("NODES=0 (soundings as nodes)", soundings_mesh), ("NODES=1 (quality, constant)",
                                                                        meshes["constant"])]
            picture(args.pictures / "coos_survey_nodes0_nodes1.png", label, panels)
            x0, y0 = np.median(soundings_mesh.nodes[:, :2], axis=0)
            picture(args.pictures / "coos_survey_closeup.png", f"{label}: close-up", panels,
                    window=(x0 - 1500, y0 - 1500, x0 + 1500, y0 + 1500))
    return 0


if __name__ == "__main__":
    sys.exit(main())
