"""Scale: the core on 5,000,000 nodes, and generatemesh end to end on GeoPackages of points.

    .venv/bin/python bench/bench_scale.py [--core 5000000] [--layer 5000,100000,1000000] [--method adaptive] [--no-peers]

Each run is a separate process, so its peak memory (max RSS) is its own. A layer run goes
through processing.run with a feedback that records the progress and the log lines it reports,
as the toolbox dialog's does, and writes every output to GeoPackage plus the AdH files. Its
stages are the algorithm's own log: reading, meshing (the core), writing the layers, the AdH
files, and what passes after the algorithm returned until processing.run came back. Peers on the
same points in the same process: QGIS's own TIN mesh (native:tinmeshcreation, on the same
GeoPackage, to 2DM), scipy's Delaunay and PythonCDT alone. Prints Markdown tables.
"""

from __future__ import annotations

import argparse
import json
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def core_run(n: int, method: str) -> dict:
    import numpy as np

    from automesh.core import generate_mesh

    rng = np.random.default_rng(1)
    xyz = np.column_stack([rng.random((n, 2)) * 50000.0 + [500000.0, 4000000.0], rng.random(n) * 20])
    started = time.perf_counter()
    mesh = generate_mesh(xyz, boundary_method=method)
    return {"what": f"core generate_mesh, {n:,} uniform random nodes", "seconds": time.perf_counter() - started,
            "elements": int(mesh.triangles.shape[0]), "dropped": int(mesh.dropped_rows.size),
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def soundings_gpkg(n: int, folder: Path):
    """``(path, xyz)``: ``n`` uniform random soundings in a GeoPackage (EPSG:32618, depth field)."""
    import numpy as np
    from osgeo import ogr, osr

    rng = np.random.default_rng(2)
    side = 20000.0 * (n / 1_000_000) ** 0.5
    xyz = np.column_stack([rng.random((n, 2)) * side + [500000.0, 4000000.0], rng.random(n) * 20])
    path = folder / f"soundings_{n}.gpkg"
    data = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(32618)
    layer = data.CreateLayer("soundings", srs, ogr.wkbPoint)
    layer.CreateField(ogr.FieldDefn("depth", ogr.OFTReal))
    layer.StartTransaction()
    definition = layer.GetLayerDefn()
    for x, y, z in xyz.tolist():
        feature = ogr.Feature(definition)
        point = ogr.Geometry(ogr.wkbPoint)
        point.AddPoint_2D(x, y)
        feature.SetGeometry(point)
        feature.SetField(0, z)
        layer.CreateFeature(feature)
    layer.CommitTransaction()
    data = None
    return path, xyz


def layer_run(n: int, method: str, peers: bool = True) -> dict:
    import os

    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    import numpy as np
    from qgis.core import QgsApplication, QgsProcessingFeedback

    app = QgsApplication([], False)
    app.initQgis()
    sys.path.append("/usr/share/qgis/python/plugins")
    import processing
    from processing.core.Processing import Processing

    Processing.initialize()
    import automesh

    plugin = automesh.classFactory(None)
    plugin.initProcessing()
    folder = Path(tempfile.mkdtemp(prefix="automesh-scale-"))
    path, xyz = soundings_gpkg(n, folder)

    class Recorder(QgsProcessingFeedback):
        def __init__(self):
            super().__init__()
            self.values, self.lines = [], []
            self.progressChanged.connect(self.values.append)

        def pushInfo(self, info):  # noqa: N802 (QGIS's name)
            self.lines.append(info)

    feedback = Recorder()
    started = time.perf_counter()
    result = processing.run("automesh:generatemesh", {
        "INPUT": str(path), "Z_FIELD": "depth", "BOUNDARY_METHOD": 1 if method == "adaptive" else 0,
        "OUTPUT_MESH": str(folder / "mesh.gpkg"), "OUTPUT_BOUNDARY": str(folder / "boundary.gpkg"),
        "OUTPUT_DROPPED": str(folder / "dropped.gpkg"), "OUTPUT_ADH": str(folder / "run.2dm")}, feedback=feedback)
    seconds = time.perf_counter() - started
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0

    def logged(pattern: str) -> float:
        for line in feedback.lines:
            found = re.search(pattern, line)
            if found:
                return float(found.group(1))
        return float("nan")

    stages = {"reading": logged(r"^reading: ([\d.]+) s"), "meshing": logged(r"^mesh: .*\(([\d.]+) s\)$"),
              "layers": logged(r"^writing layers: ([\d.]+) s"), "adh": logged(r"^AdH files: ([\d.]+) s"),
              "done": logged(r"^done in ([\d.]+) s")}
    engine = next((re.search(r"\((.*?)[;)]", line).group(1) for line in feedback.lines
                   if line.startswith("triangulation (")), "?")
    if not peers:
        return {"seconds": seconds, "peak_mb": peak, "elements": int(result["ELEMENT_COUNT"]),
                "progress": f"{len(feedback.values)} updates, last {max(feedback.values):.0f}%",
                "stages": stages, "after": seconds - stages["done"], "engine": engine, "tin": None,
                "qhull": None, "cdt": None}
    began = time.perf_counter()
    processing.run("native:tinmeshcreation", {
        "SOURCE_DATA": [{"source": str(path), "type": 0, "attributeIndex": 1}], "MESH_FORMAT": 0,
        "CRS_OUTPUT": "EPSG:32618", "OUTPUT_MESH": str(folder / "tin.2dm")}, feedback=QgsProcessingFeedback())
    tin = time.perf_counter() - began
    from scipy.spatial import Delaunay

    began = time.perf_counter()
    Delaunay(xyz[:, :2])
    qhull = time.perf_counter() - began
    cdt_seconds = None
    try:
        import pythoncdt as cdt

        began = time.perf_counter()
        alone = cdt.Triangulation(cdt.VertexInsertionOrder.AUTO, cdt.IntersectingConstraintEdges.NOT_ALLOWED, 0.0)
        alone.insert_vertices(np.ascontiguousarray(xyz[:, :2]))
        alone.erase_super_triangle()
        alone.triangles_array()
        cdt_seconds = time.perf_counter() - began
    except ImportError:
        pass
    return {"n": n, "seconds": seconds, "elements": int(result["ELEMENT_COUNT"]), "dropped": int(result["DROPPED_COUNT"]),
            "peak_mb": peak, "progress": f"{len(feedback.values)} updates, last {max(feedback.values):.0f}%",
            "stages": stages, "after": seconds - stages["done"], "engine": engine, "tin": tin, "qhull": qhull,
            "cdt": cdt_seconds}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--core", type=int, default=5_000_000)
    parser.add_argument("--layer", default="5000,100000,1000000", help="comma-separated point counts")
    parser.add_argument("--method", default="adaptive")
    parser.add_argument("--no-peers", action="store_true", help="time generatemesh alone (no QGIS TIN, Qhull, PythonCDT)")
    parser.add_argument("--child", choices=("core", "layer"), help=argparse.SUPPRESS)
    parser.add_argument("--no-write", dest="write", action="store_false", help="print only; leave docs/benchmarks.md")
    parser.add_argument("--n", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        row = core_run(args.n, args.method) if args.child == "core" else layer_run(args.n, args.method, not args.no_peers)
        print(json.dumps(row))
        return 0
    sys.path.insert(0, str(HERE))
    from report import Table

    def child(kind: str, n: int):
        answer = subprocess.run([sys.executable, __file__, "--child", kind, "--n", str(n), "--method", args.method]
                                + (["--no-peers"] if args.no_peers else []), capture_output=True, text=True)
        if answer.returncode != 0:
            why = answer.stderr.strip().splitlines()[-1] if answer.stderr.strip() else f"exit {answer.returncode}"
            print(f"{kind} {n:,} failed: {why}")
            return None
        return json.loads(answer.stdout.strip().splitlines()[-1])

    layer_sizes = [int(v) for v in args.layer.split(",") if v.strip() and int(v) > 0]
    if layer_sizes:
        with Table(f"scale/layer-{args.method}" + ("-alone" if args.no_peers else ""), write=args.write) as out:
            out("generatemesh end to end (GeoPackage in, three GeoPackage layers and the AdH files out), seconds:\n")
            out("| points | engine | reading | meshing | layers | AdH files | after return | total | peak MB | elements "
                "| progress | QGIS TIN mesh | Qhull alone | PythonCDT alone |")
            out("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|")
            for n in layer_sizes:
                row = child("layer", n)
                if row is None:
                    continue
                st = row["stages"]
                cdt = f"{row['cdt']:.2f}" if row["cdt"] is not None else "not installed"
                tin = f"{row['tin']:.2f}" if row["tin"] is not None else "not run"
                qhull = f"{row['qhull']:.2f}" if row["qhull"] is not None else "not run"
                out(f"| {n:,} | {row['engine']} | {st['reading']:.1f} | {st['meshing']:.1f} | {st['layers']:.1f} | "
                    f"{st['adh']:.1f} | {row['after']:.1f} | {row['seconds']:.2f} | {row['peak_mb']:,.0f} | "
                    f"{row['elements']:,} | {row['progress']} | {tin} | {qhull} | {cdt} |")
    if args.core > 0:
        with Table(f"scale/core-{args.method}", write=args.write) as out:
            out("| run | seconds | elements | dropped | peak MB |")
            out("|---|---:|---:|---:|---:|")
            row = child("core", args.core)
            if row is not None:
                out(f"| {row['what']} | {row['seconds']:.1f} | {row['elements']:,} | {row['dropped']} | "
                    f"{row['peak_mb']:,.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
