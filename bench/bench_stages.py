"""Where the quality mesh's time goes: each stage of NODES=1 at about 30k, 300k and 1M elements
on a real outline, beside Shewchuk's Triangle on the same outline at the same element count.

    .venv/bin/python bench/bench_stages.py [--case shinnecock] [--elements 30000,300000,1000000]

Each run is the plugin's: the soundings mesh first (its boundary is the domain, its TIN the
bed; not timed), then the quality mesh, constant size (MIN_SIZE = MAX_SIZE = ELEMENT_SIZE) and,
at the smallest count, also graded by depth. The stages are timed between the progress messages
that end them:

  size function   the shore, channel and narrow-water samples, their triangulation, grading
  mesher          the rings resampled at the size, then Gmsh (the strips, its processes, the
                  join) or the lattice engine (lattices, PythonCDT, a move between rounds)
  smoothing       the ODT moves towards the size function
  depths          every node's depth from the soundings
  rest            orientation, rings, numbering and the quality report

Triangle (``pip install triangle``, for this comparison only: its licence keeps it out of the
plugin) meshes the same domain's polygon with ``pq30a<area>``, the area chosen so its element
count matches (one run to calibrate, the second timed); the row is left out where it is absent.
"""

from __future__ import annotations

import argparse
import resource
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
from machine import machine_line  # noqa: E402
from report import StageClock, Table, add_write_option  # noqa: E402

from automesh.core import generate_mesh  # noqa: E402
from automesh.core.mesh import triangle_quality  # noqa: E402
from automesh.core.progress import Progress  # noqa: E402
from automesh.core.remesh import ENGINES, QualityOptions, quality_mesh  # noqa: E402
from automesh.core.remesh import report as rp  # noqa: E402
from automesh.core.remesh.lattice import ring_segments  # noqa: E402

MESHERS = [engine for engine in ENGINES if engine != "auto"]  # "auto" is one of them
STAGES = ((("size function on",), "size function"), (("Gmsh", "lattice engine (PythonCDT):"), "mesher"),
          (("nodes smoothed",), "smoothing"), (("depths:",), "depths"))


def peak_mb() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    worker = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(own, worker) / 1024.0


def timed_quality_mesh(soundings_mesh, options: QualityOptions):
    """``(mesh, {stage: seconds}, total seconds)``."""
    clock = StageClock(STAGES)
    mesh = quality_mesh(soundings_mesh, options=options, progress=Progress(lambda f, m: clock(m) if m else None))
    seconds, total = clock.seconds()
    return mesh, seconds, total


def quality_columns(xy: np.ndarray, triangles: np.ndarray, size: float) -> str:
    quality = triangle_quality(xy, triangles)
    angle = quality["min_angle"]
    corners = xy[triangles]
    edges = np.hypot(*(corners - np.roll(corners, 1, axis=1)).transpose(2, 0, 1))
    return (f"{100 * (angle >= 30).mean():.2f}% | {np.median(angle):.1f} | {np.median(edges) / size:.2f}")


def triangle_run(domain, elements: int):
    """``(xy, triangles, seconds)`` of Triangle on ``domain`` with about ``elements``, or None."""
    try:
        import triangle
    except ImportError:
        return None
    vertices, segments = ring_segments(domain)
    holes = [shapely.Polygon(ring).representative_point().coords[0] for part in shapely.get_parts(domain)
             for ring in part.interiors]
    origin = vertices.mean(axis=0)
    data = {"vertices": vertices - origin, "segments": segments}
    if holes:
        data["holes"] = np.asarray(holes) - origin
    area = float(shapely.area(domain)) / elements
    for _ in range(2):
        started = time.perf_counter()
        out = triangle.triangulate(data, f"pq30a{area:.6f}Q")
        seconds = time.perf_counter() - started
        area *= out["triangles"].shape[0] / elements
    return out["vertices"] + origin, out["triangles"].astype(np.int64), seconds


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="shinnecock", choices=sorted(realdata.CASES))
    parser.add_argument("--elements", default="30000,300000,1000000")
    add_write_option(parser)
    args = parser.parse_args()
    print(machine_line())
    case = realdata.projected_case(args.case)
    if case is None:
        print(f"skipped: {realdata.missing_reason(*realdata.CASES[args.case])}")
        return 0
    xyz, _ = case
    soundings_mesh = generate_mesh(xyz)
    domain = soundings_mesh.boundary
    area = float(shapely.area(domain))
    counts = [int(c) for c in args.elements.split(",")]
    runs = [(count, "constant") for count in counts] + [(counts[0], "depth")]
    with Table(f"quality/stages-{args.case}", write=args.write and counts == [30000, 300000, 1000000]) as out:
        out(f"{realdata.LABELS[args.case]}, its soundings mesh's outline ({area / 1e6:,.0f} km2) as the domain\n")
        out("| mesher | size mode | elements | size function s | mesher s | smoothing s | depths s | rest s | total s | "
            ">= 30 deg | median angle | median edge / size | graded | peak MB |")
        out("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for count, mode in runs:
            size = float(np.sqrt(area / (count * np.sqrt(3.0) / 4.0)))
            totals = []
            for engine in MESHERS:
                if mode == "constant":
                    options = QualityOptions(element_size=size, min_size=size, max_size=size, engine=engine)
                else:
                    options = QualityOptions(element_size=size, size_mode="depth", engine=engine)
                mesh, seconds, total = timed_quality_mesh(soundings_mesh, options)
                totals.append(total)
                stage_columns = " | ".join(f"{seconds[stage]:.2f}" for stage in ("size function", "mesher", "smoothing",
                                                                                  "depths", "rest"))
                graded = rp.size_report(mesh, options.grading)["graded_pairs"]
                out(f"| AutoMesh NODES=1, {engine} | {mode} | {mesh.triangles.shape[0]:,} | {stage_columns} | "
                    f"{total:.2f} | {quality_columns(mesh.nodes[:, :2], mesh.triangles, size)} | {100 * graded:.1f}% | "
                    f"{peak_mb():,.0f} |")
            if mode == "constant":
                reference = triangle_run(domain, mesh.triangles.shape[0])
                if reference is not None:
                    xy, triangles, tri_seconds = reference
                    ratios = ", ".join(f"{engine} {t / tri_seconds:.1f}x" for engine, t in zip(MESHERS, totals))
                    out(f"| Triangle pq30 (reference; AutoMesh {ratios}) | constant | {triangles.shape[0]:,} | | | | | | "
                        f"{tri_seconds:.2f} | {quality_columns(xy, triangles, size)} | | |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
