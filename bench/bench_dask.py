"""Rasters larger than memory on Dask: a VRT of tiles meshed by windows, on 1 and on 2 workers.

    .venv/bin/python bench/bench_dask.py [--folder /tmp/automesh-dem] [--rows 25000 --cols 40000]
        [--size 33] [--mesher gmsh] [--workers 1,2] [--no-write]

The raster is bench/synthetic_dem.py's (10^9 cells of 2 m by default, built once into
``--folder``, about a minute). Each worker count runs in a process of its own: the quality mesh
(NODES=1) of the water below 0 m at ELEMENT_SIZE ``--size`` through ``windowed_raster_mesh`` on
a local Dask cluster. A thread samples every half second the memory (RSS) of each worker
process with its Gmsh processes, and of the process that runs the mesh (the client: the whole
mesh passes through it). The stages are the run's own log: the windows' contours, the size
function and rings, Gmsh's strips (the Dask tasks), the nodes' depths read by windows. Then the
meshes of the runs are compared: element counts and quality table. Prints Markdown tables.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

# (the log line's start, the stage that ends there)
STAGES = ((("quality mesh:",), "windows' contours"), (("Gmsh: ",), "size, rings, Gmsh strips"),
          (("depths:",), "smoothing, depths"))


class MemorySampler(threading.Thread):
    """Every half second: the RSS of this process (the client) and of each worker process (a
    direct child started by multiprocessing) with its children (its Gmsh processes); the peaks, MB."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.stop = threading.Event()
        self.client_peak = 0.0
        self.workers = {}

    def run(self) -> None:
        import psutil

        me = psutil.Process()
        while not self.stop.wait(0.5):
            self.client_peak = max(self.client_peak, me.memory_info().rss / 2**20)
            for child in me.children():
                try:
                    line = " ".join(child.cmdline())
                    if "spawn_main" not in line or "resource_tracker" in line:
                        continue
                    rss = sum(p.memory_info().rss for p in [child, *child.children(recursive=True)]) / 2**20
                    self.workers[child.pid] = max(self.workers.get(child.pid, 0.0), rss)
                except psutil.Error:
                    continue


def one_run(vrt: str, workers: int, size: float, mesher: str) -> dict:
    import numpy as np
    from report import StageClock

    from automesh.core.progress import Progress
    from automesh.core.remesh import QualityOptions
    from automesh.core.remesh.report import shape_report, size_report
    from automesh.core.tasks import Cluster
    from automesh.core.windows import RasterFile, windowed_raster_mesh

    raster = RasterFile.open(vrt)
    log, strips = [], float("nan")
    clock = StageClock(STAGES)

    def report(fraction, message):
        nonlocal strips
        if message:
            log.append(f"{clock(message):7.1f} s  {message}")
            if message.startswith("Gmsh: "):
                strips = float(message.rsplit(",", 1)[1].split()[0])

    sampler = MemorySampler()
    sampler.start()
    mesh = windowed_raster_mesh(raster, quality=QualityOptions(element_size=size, engine=mesher), z_is_depth=False,
                                cluster=Cluster(workers=workers), progress=Progress(report))
    seconds, total = clock.seconds("numbering, rest")
    sampler.stop.set()
    sampler.join()
    shape, sizes = shape_report(mesh), size_report(mesh, 0.25)
    angles = mesh.quality["min_angle"]
    return {"workers": workers, "total": total, "seconds": seconds, "strips": strips,
            "elements": int(mesh.triangles.shape[0]), "nodes": int(mesh.nodes.shape[0]),
            "dropped": int(mesh.dropped_rows.size), "share_30": float((angles >= 30).mean()),
            "median_angle": shape["median_angle"], "median_edge": sizes["median_edge"] / size,
            "graded": sizes["graded_pairs"], "client_mb": max(sampler.client_peak,
                                                               resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024),
            "worker_mb": sorted(sampler.workers.values(), reverse=True), "log": log,
            "z_range": [float(np.nanmin(mesh.nodes[:, 2])), float(np.nanmax(mesh.nodes[:, 2]))]}


def windows_only(vrt: str, workers: list, repeats: int) -> list:
    """``[(workers, seconds)]``: the windows' contours alone on a started local cluster, in turns."""
    from automesh.core.tasks import Cluster, Runner
    from automesh.core.windows import RasterFile, WaterJob, window_water, windows

    raster = RasterFile.open(vrt)
    cut = windows(raster.rows, raster.cols)
    job = WaterJob(raster, 0.0, False, 32)
    out = []
    for _ in range(repeats):
        for count in workers:
            with Runner(Cluster(workers=count)) as runner:
                runner.map(window_water, cut[:2], shared=job)  # the workers started and warm
                started = time.perf_counter()
                runner.map(window_water, cut, shared=job)
                out.append((count, time.perf_counter() - started))
                print(f"{count} workers: {out[-1][1]:.1f} s", flush=True)
    return out


def main() -> int:
    from report import Table, add_write_option
    from synthetic_dem import build

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--folder", type=Path, default=Path("/tmp/automesh-dem"))
    parser.add_argument("--rows", type=int, default=25000)
    parser.add_argument("--cols", type=int, default=40000)
    parser.add_argument("--size", type=float, default=33.0)
    parser.add_argument("--mesher", default="gmsh", choices=("auto", "gmsh", "lattice"))
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--run", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--windows-only", type=int, default=0, metavar="REPEATS",
                        help="time the windows' contours alone, REPEATS turns of each worker count")
    add_write_option(parser)
    arguments = parser.parse_args()
    folder = arguments.folder / f"{arguments.rows}x{arguments.cols}"
    if arguments.run:
        print(json.dumps(one_run(str(folder / "dem.vrt"), arguments.run, arguments.size, arguments.mesher)))
        return 0
    started = time.perf_counter()
    vrt = build(folder, arguments.rows, arguments.cols, 5000, 2.0)
    print(f"{vrt}: {arguments.rows * arguments.cols / 1e9:.2f} billion cells ({time.perf_counter() - started:.0f} s "
          "to build or find)", flush=True)
    counts = [int(w) for w in arguments.workers.split(",")]
    if arguments.windows_only:
        timed = windows_only(str(vrt), counts, arguments.windows_only)
        with Table(f"dask/{arguments.rows}x{arguments.cols}-windows", write=arguments.write) as out:
            out(f"The windows' contours alone ({len(timed) // len(counts)} turns of each worker count, the workers "
                "started, the tiles in the page cache):")
            out()
            out("| workers | seconds | per window per worker |")
            out("|---|---|---|")
            from automesh.core.windows import windows

            count = len(windows(arguments.rows, arguments.cols))
            for workers in counts:
                seconds = [t for w, t in timed if w == workers]
                out(f"| {workers} | {', '.join(f'{t:.1f}' for t in seconds)} | "
                    f"{min(seconds) * workers / count:.3f} s |")
        return 0
    runs = []
    for workers in counts:
        command = [sys.executable, __file__, "--folder", str(arguments.folder), "--rows", str(arguments.rows),
                   "--cols", str(arguments.cols), "--size", str(arguments.size), "--mesher", arguments.mesher,
                   "--run", str(workers)]
        done = subprocess.run(command, capture_output=True, text=True, env=dict(os.environ))
        if done.returncode != 0:
            print(done.stderr[-3000:])
            return 1
        runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
        print("\n".join(runs[-1]["log"]), flush=True)
    key = f"dask/{arguments.rows}x{arguments.cols}-{arguments.size:g}m-{arguments.mesher}"
    with Table(key, write=arguments.write) as out:
        out(f"A synthetic coast of {arguments.rows:,} x {arguments.cols:,} cells of 2 m "
            f"({arguments.rows * arguments.cols / 1e9:.2f} billion; a VRT of 5,000-cell GeoTIFF tiles, float32), "
            f"meshed with NODES=1, ELEMENT_SIZE {arguments.size:g} m, MESHER {arguments.mesher}, by windows of 2,048 "
            "cells on a local Dask cluster on this machine.")
        out()
        stages = list(runs[0]["seconds"])
        out("| workers | " + " | ".join(f"{s} s" for s in stages) + " | Gmsh strips alone s | total s | elements "
            "| peak MB per worker | peak MB client |")
        out("|" + "---|" * (len(stages) + 6))
        for run in runs:
            out(f"| {run['workers']} | " + " | ".join(f"{run['seconds'][s]:.1f}" for s in stages) +
                f" | {run['strips']:.1f} | {run['total']:.1f} | {run['elements']:,} | "
                f"{', '.join(f'{m:.0f}' for m in run['worker_mb'][:run['workers']])} | {run['client_mb']:.0f} |")
        out()
        out("| workers | elements | nodes | dropped cells | >= 30 deg | median angle | median edge / size | graded |")
        out("|---|---|---|---|---|---|---|---|")
        for run in runs:
            out(f"| {run['workers']} | {run['elements']:,} | {run['nodes']:,} | {run['dropped']:,} | "
                f"{100 * run['share_30']:.2f}% | {run['median_angle']:.1f} | {run['median_edge']:.2f} | "
                f"{100 * run['graded']:.1f}% |")
        if len(runs) > 1:
            first, last = min(runs, key=lambda r: r["workers"]), max(runs, key=lambda r: r["workers"])
            out()
            out(f"Speed-up of the Gmsh strips from {first['workers']} to {last['workers']} workers: "
                f"{first['strips'] / last['strips']:.2f}x; of the whole run: {first['total'] / last['total']:.2f}x. "
                f"Elements differ by {abs(first['elements'] - last['elements']) / first['elements']:.4%}.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
