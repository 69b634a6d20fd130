"""Scale: the core on 5,000,000 nodes, and generatemesh on a 1,000,000-point GeoPackage.

    .venv/bin/python bench/bench_scale.py [--core 5000000] [--layer 1000000] [--method adaptive]

Each run is a separate process, so its peak memory (max RSS) is its own. The layer run goes
through processing.run with a feedback that records the progress it reports, as the toolbox
dialog's does. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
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


def layer_run(n: int, method: str) -> dict:
    import os

    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    import numpy as np
    from qgis.core import (
        QgsApplication,
        QgsFeature,
        QgsField,
        QgsFields,
        QgsGeometry,
        QgsPoint,
        QgsProcessingFeedback,
        QgsVectorFileWriter,
        QgsVectorLayer,
    )

    app = QgsApplication([], False)
    app.initQgis()
    sys.path.append("/usr/share/qgis/python/plugins")
    import processing
    from processing.core.Processing import Processing

    Processing.initialize()
    import automesh

    plugin = automesh.classFactory(None)
    plugin.initProcessing()
    from automesh.algorithms.compat import FIELD_DOUBLE

    folder = Path(tempfile.mkdtemp(prefix="automesh-scale-"))
    path = folder / "soundings.gpkg"
    rng = np.random.default_rng(2)
    xyz = np.column_stack([rng.random((n, 2)) * 20000.0 + [500000.0, 4000000.0], rng.random(n) * 20])
    memory = QgsVectorLayer("Point?crs=EPSG:32618", "soundings", "memory")
    fields = QgsFields()
    fields.append(QgsField("depth", FIELD_DOUBLE))
    memory.dataProvider().addAttributes(fields.toList())
    memory.updateFields()
    features = []
    for x, y, z in xyz.tolist():
        feature = QgsFeature(memory.fields())
        feature.setGeometry(QgsGeometry(QgsPoint(x, y)))
        feature.setAttributes([z])
        features.append(feature)
    memory.dataProvider().addFeatures(features)
    options = QgsVectorFileWriter.SaveVectorOptions()
    options.driverName = "GPKG"
    QgsVectorFileWriter.writeAsVectorFormatV2(memory, str(path), memory.transformContext(), options)
    del features, memory

    class Recorder(QgsProcessingFeedback):
        def __init__(self):
            super().__init__()
            self.values = []
            self.progressChanged.connect(self.values.append)

    feedback = Recorder()
    started = time.perf_counter()
    result = processing.run("automesh:generatemesh", {
        "INPUT": str(path), "Z_FIELD": "depth", "BOUNDARY_METHOD": 1 if method == "adaptive" else 0,
        "OUTPUT_MESH": str(folder / "mesh.gpkg"), "OUTPUT_BOUNDARY": str(folder / "boundary.gpkg"),
        "OUTPUT_DROPPED": str(folder / "dropped.gpkg"), "OUTPUT_ADH": str(folder / "run.2dm")}, feedback=feedback)
    seconds = time.perf_counter() - started
    return {"what": f"generatemesh on a {n:,}-point GeoPackage (+ AdH files)", "seconds": seconds,
            "elements": int(result["ELEMENT_COUNT"]), "dropped": int(result["DROPPED_COUNT"]),
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "progress": f"{len(feedback.values)} updates, last {max(feedback.values):.0f}%"}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--core", type=int, default=5_000_000)
    parser.add_argument("--layer", type=int, default=1_000_000)
    parser.add_argument("--method", default="adaptive")
    parser.add_argument("--child", choices=("core", "layer"), help=argparse.SUPPRESS)
    parser.add_argument("--n", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        run = core_run if args.child == "core" else layer_run
        print(json.dumps(run(args.n, args.method)))
        return 0
    sys.path.insert(0, str(HERE))
    from machine import machine_line

    print(f"Machine: {machine_line()}\nMethod: {args.method}\n")
    print("| run | seconds | elements | dropped | peak MB | progress |")
    print("|---|---:|---:|---:|---:|---|")
    for child, n in (("core", args.core), ("layer", args.layer)):
        if n <= 0:
            continue
        answer = subprocess.run([sys.executable, __file__, "--child", child, "--n", str(n), "--method", args.method],
                                capture_output=True, text=True)
        if answer.returncode != 0:
            why = answer.stderr.strip().splitlines()[-1] if answer.stderr.strip() else f"exit {answer.returncode}"
            print(f"| {child} {n:,} | failed: {why} | | | | |")
            continue
        row = json.loads(answer.stdout.strip().splitlines()[-1])
        print(f"| {row['what']} | {row['seconds']:.1f} | {row['elements']:,} | {row['dropped']} | {row['peak_mb']:,.0f} | "
              f"{row.get('progress', '')} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
