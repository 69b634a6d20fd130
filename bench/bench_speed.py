"""Speed and memory of the core pipeline against scipy's Delaunay on the same points.

    .venv/bin/python bench/bench_speed.py [--max 1000000] [--repeats 3] [--method chetn|adaptive]
                                          [--engine auto|pythoncdt|qhull]

The paper's eight random sets (64 to 8192 nodes, doubling) and on, doubling, to 1,000,000
uniform random nodes in one 10 km square (UTM-sized coordinates). Each size runs in its own
process so that peak memory (max RSS) is that run's own. Per stage (scatter-set checks,
triangulation, boundary, filtering with the Mesh's assembly) the median seconds over the
repeats; "engine" is the triangulation engine that ran. Peers timed in the same process on the
same points: scipy.spatial.Delaunay (Qhull) on the raw coordinates and on coordinates centred on
the data (Qhull at its best), and PythonCDT alone (where installed). "x Qhull" is the total over
Qhull's Delaunay alone, "x Qhull centred" over the centred one; "/ doubling" is how much the
total grows from the previous size. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT.parent)) if (ROOT.parent / "automesh").exists() else None


def points(n: int, seed: int = 1):
    import numpy as np

    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * 10000.0 + [500000.0, 4000000.0]
    return np.column_stack([xy, rng.random(n) * 20.0])


def run_one(n: int, repeats: int, method: str, engine: str) -> dict:
    """Runs in a child process: timings of one size."""
    import numpy as np
    from scipy.spatial import Delaunay

    from automesh.core import generate_mesh
    from automesh.core.engine import pythoncdt_version, resolve
    from automesh.core.progress import Progress

    xyz = points(n)
    stages = {"scatter": [], "boundary": [], "triangulation": [], "filtering": [], "total": [], "qhull": [], "qhull_centred": [],
              "cdt": []}
    result = {}
    for _ in range(repeats):
        marks = []
        start = time.perf_counter()

        def on_progress(fraction, message, marks=marks):
            if message and fraction is not None:
                marks.append((message.split(":")[0].split(" (")[0], time.perf_counter()))

        mesh = generate_mesh(xyz, boundary_method=method, progress=Progress(on_progress), engine=engine)
        end = time.perf_counter()
        times = {}
        for label, moment in marks:
            times.setdefault(label, moment)
        # Stages in the order the method ran them: each lasts until the next one's mark.
        stamps = sorted((moment, label) for label, moment in times.items()
                        if label in ("scatter set", "boundary", "triangulation"))
        stamps.append((end, "filter"))
        previous = start
        durations = {}
        for moment, label in stamps:
            durations[label] = moment - previous
            previous = moment
        stages["scatter"].append(durations["scatter set"])
        stages["boundary"].append(durations["boundary"])
        stages["triangulation"].append(durations["triangulation"])
        stages["filtering"].append(durations["filter"])
        stages["total"].append(end - start)
        began = time.perf_counter()
        Delaunay(xyz[:, :2])
        stages["qhull"].append(time.perf_counter() - began)
        centred = xyz[:, :2] - 0.5 * (xyz[:, :2].min(axis=0) + xyz[:, :2].max(axis=0))
        began = time.perf_counter()
        Delaunay(centred)  # Qhull at its best: on raw UTM coordinates it loses time to the offset
        stages["qhull_centred"].append(time.perf_counter() - began)
        if pythoncdt_version():
            import pythoncdt as cdt

            began = time.perf_counter()
            alone = cdt.Triangulation(cdt.VertexInsertionOrder.AUTO, cdt.IntersectingConstraintEdges.NOT_ALLOWED, 0.0)
            alone.insert_vertices(np.ascontiguousarray(xyz[:, :2]))
            alone.erase_super_triangle()
            alone.triangles_array()
            stages["cdt"].append(time.perf_counter() - began)
        result = {"elements": int(mesh.triangles.shape[0]), "dropped": int(mesh.dropped_rows.size),
                  "boundary_nodes": int(len(mesh.boundary_nodes)), "engine": resolve(engine)}
    result.update({k: statistics.median(v) if v else None for k, v in stages.items()})
    result["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    result["n"] = n
    return result


def sizes(maximum: int):
    n = 64
    while n < maximum:
        yield n
        n *= 2
    yield maximum


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--method", default="adaptive")
    parser.add_argument("--engine", default="auto")
    parser.add_argument("--child", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--no-write", dest="write", action="store_false", help="print only; leave docs/benchmarks.md")
    args = parser.parse_args()
    if args.child:
        print(json.dumps(run_one(args.child, args.repeats, args.method, args.engine)))
        return 0
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from report import Table

    with Table(f"speed/{args.method}-{args.engine}", write=args.write) as out:
        out(f"Method: {args.method}, filter centroid, engine {args.engine}; median of {args.repeats} runs; "
            "uniform random nodes in a 10 km square\n")
        out("| nodes | engine | scatter s | triangulation s | boundary s | filtering s | total s | Qhull alone s "
            "| Qhull centred s | PythonCDT alone s | x Qhull | x Qhull centred | / doubling | peak MB | boundary nodes "
            "| dropped |")
        out("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        previous = None
        for n in sizes(args.max):
            answer = subprocess.run([sys.executable, __file__, "--child", str(n), "--repeats", str(args.repeats),
                                     "--method", args.method, "--engine", args.engine],
                                    capture_output=True, text=True, check=True)
            row = json.loads(answer.stdout.strip().splitlines()[-1])
            growth = f"{row['total'] / previous['total']:.2f}" if previous else ""
            if previous and n != previous["n"] * 2:
                growth += f" (x{n / previous['n']:.2f} nodes)"
            cdt = f"{row['cdt']:.3f}" if row["cdt"] is not None else "not installed"
            out(f"| {n:,} | {row['engine']} | {row['scatter']:.3f} | {row['triangulation']:.3f} | "
                f"{row['boundary']:.3f} | {row['filtering']:.3f} | {row['total']:.3f} | {row['qhull']:.3f} | "
                f"{row['qhull_centred']:.3f} | {cdt} | {row['total'] / row['qhull']:.2f} | "
                f"{row['total'] / row['qhull_centred']:.2f} | {growth} | {row['peak_mb']:.0f} | {row['boundary_nodes']:,} | "
                f"{row['dropped']} |")
            previous = row
    return 0


if __name__ == "__main__":
    sys.exit(main())
