"""Speed of vessel routing on meshes of 10,000 to 1,000,000 nodes.

    .venv/bin/python bench/bench_route.py [--max 1000000]

Each mesh: uniform random nodes in a square (AutoMesh's generate_mesh), the bed a basin 2 to
20 m deep with a 5 m shoal across it that a dredged 12 m channel cuts, so the route must find
the channel. One route across the basin for a draft of 8 m (the shoal makes it take the
channel). Stages timed in the core: the graph of edges, the controlling depth (a maximum
spanning tree), A* (scipy's Dijkstra on reduced costs), the string pulling. The peer: scipy's
Dijkstra alone on the same edges from the start node (what the search costs without the
heuristic's bookkeeping). Each size in its own process; peak memory is that process's.
Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def child(n: int) -> dict:
    import numpy as np

    from automesh.core import generate_mesh
    from automesh.core import route as routing

    rng = np.random.default_rng(3)
    side = 10.0 * n ** 0.5  # about 10 m between nodes
    xy = rng.random((n, 2)) * side
    x, y = xy[:, 0] / side, xy[:, 1] / side
    depth = 2.0 + 18.0 * (1 - (2 * x - 1) ** 2) * (1 - (2 * y - 1) ** 2)
    shoal = np.abs(x + y - 1.0) < 0.05
    depth = np.where(shoal, 5.0, depth)
    depth = np.where(np.abs(x - y) < 0.02, np.maximum(depth, 12.0), depth)  # the dredged channel
    mesh = generate_mesh(np.column_stack([xy, depth]), numbering="input")
    start, end = np.array([0.25, 0.4]) * side, np.array([0.75, 0.6]) * side  # either side of the shoal
    times = {}
    began = time.perf_counter()
    graph = routing._Graph(mesh)
    water = routing.water_depth(mesh)
    navigable = water >= 8.5
    times["graph"] = time.perf_counter() - began
    first = int(np.argmin(np.hypot(*(mesh.nodes[:, :2] - start).T)))
    last = int(np.argmin(np.hypot(*(mesh.nodes[:, :2] - end).T)))
    began = time.perf_counter()
    bottleneck, _ = routing.controlling_depth(graph, water, first, last)
    times["bottleneck"] = time.perf_counter() - began
    began = time.perf_counter()
    nodes = routing.shortest_path(graph, navigable, first, last)
    times["astar"] = time.perf_counter() - began
    began = time.perf_counter()
    open_element = navigable[graph.triangles].all(axis=1)
    stops = [(graph.xy[v], ("node", int(v))) for v in nodes]
    graph.prepare_incident(nodes)
    kept = routing.pull_string(graph, open_element, stops)
    times["pulling"] = time.perf_counter() - began
    began = time.perf_counter()
    route = routing.vessel_route(mesh, start, end, draft=8.0)
    times["total"] = time.perf_counter() - began
    from scipy.sparse.csgraph import dijkstra

    keep = navigable[graph.a] & navigable[graph.b]
    matrix = graph.matrix(graph.length, keep)
    began = time.perf_counter()
    dijkstra(matrix, directed=False, indices=first)
    times["dijkstra"] = time.perf_counter() - began
    return {"n": mesh.nodes.shape[0], "elements": int(mesh.triangles.shape[0]), **times, "length": route.length,
            "vertices": len(route.path), "node_path": int(nodes.size), "kept": len(kept),
            "controlling": bottleneck, "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max", type=int, default=1_000_000)
    parser.add_argument("--child", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--no-write", dest="write", action="store_false", help="print only; leave docs/benchmarks.md")
    args = parser.parse_args()
    if args.child:
        print(json.dumps(child(args.child)))
        return 0
    sys.path.insert(0, str(HERE))
    from report import Table

    with Table("route", write=args.write) as out:
        out("| nodes | elements | graph s | controlling depth s | A* s | string pulling s | route total s "
            "| Dijkstra alone s | route m | vertices (mesh path) | controlling depth m | peak MB |")
        out("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|")
        n = 10_000
        while n <= args.max:
            answer = subprocess.run([sys.executable, __file__, "--child", str(n)], capture_output=True, text=True,
                                    check=True)
            row = json.loads(answer.stdout.strip().splitlines()[-1])
            out(f"| {row['n']:,} | {row['elements']:,} | {row['graph']:.2f} | {row['bottleneck']:.2f} | "
                f"{row['astar']:.2f} | {row['pulling']:.2f} | {row['total']:.2f} | {row['dijkstra']:.2f} | "
                f"{row['length']:,.0f} | {row['vertices']} ({row['node_path']}) | {row['controlling']:.2f} | "
                f"{row['peak_mb']:,.0f} |")
            n = n * 10 if n * 10 <= args.max or n == args.max else args.max if n < args.max else n * 10
    return 0


if __name__ == "__main__":
    sys.exit(main())
