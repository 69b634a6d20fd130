"""A SHA-256 of every mesh the benchmarks make, to show that a refactor changed no mesh.

    .venv/bin/python bench/fingerprints.py [--groups boundary,robustness,...] [--out before.json]
    .venv/bin/python bench/fingerprints.py --against before.json

Groups: ``boundary`` (every fidelity case by every method that runs this plugin's code, and the
adaptive method at two other tightnesses and on the Qhull engine), ``robustness`` (its cases,
the cross-section sweep, the carving's own spacing and repairs), ``random`` (uniform random
sets), ``quality`` (NODES=1 of every quality case in each size mode), ``user`` (rasters,
shorelines, breaklines of the user-data benchmark). A fingerprint hashes the mesh's nodes,
triangles, materials, rings, node rows, dropped rows, their reasons and its boundary polygon.
Cases whose data is absent are left out (and said so). Prints one line per case; ``--against``
compares with an earlier run's file and exits 1 on any difference.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import shapely

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tools"))

import realdata  # noqa: E402
import synthetic  # noqa: E402

from automesh.core import generate_mesh, mesh_within_boundary  # noqa: E402
from automesh.core.boundary.adaptive import carve  # noqa: E402
from automesh.core.raster import Grid, raster_mesh  # noqa: E402
from automesh.core.remesh import QualityOptions, quality_mesh  # noqa: E402
from automesh.core.scatter import read_scatter_set  # noqa: E402
from automesh.core.shoreline import Shoreline  # noqa: E402
from automesh.core.triangulate import triangulate  # noqa: E402


def digest(*arrays) -> str:
    """The SHA-256 of ``arrays`` (numpy arrays, strings, bytes or None), each with its shape."""
    sha = hashlib.sha256()
    for item in arrays:
        if item is None:
            sha.update(b"none")
        elif isinstance(item, (bytes, str)):
            sha.update(item.encode() if isinstance(item, str) else item)
        else:
            array = np.ascontiguousarray(item)
            sha.update(str((array.dtype.str, array.shape)).encode())
            sha.update(array.tobytes())
    return sha.hexdigest()[:16]


def mesh_print(mesh) -> str:
    rings = np.concatenate([np.append(r, -1) for r in mesh.rings]) if mesh.rings else np.zeros(0, np.int64)
    polygon = shapely.to_wkb(mesh.boundary, include_srid=False) if mesh.boundary is not None else None
    return digest(mesh.nodes, mesh.triangles, mesh.materials, rings, mesh.node_rows, mesh.dropped_rows,
                  "|".join(mesh.dropped_reasons), polygon)


def boundary_group():
    methods = {
        "adaptive": dict(boundary_method="adaptive"),
        "adaptive tightness 0.5": dict(boundary_method="adaptive", tightness=0.5),
        "adaptive tightness 2": dict(boundary_method="adaptive", tightness=2.0),
        "adaptive qhull": dict(boundary_method="adaptive", engine="qhull"),
        "adaptive boundary-nodes": dict(boundary_method="adaptive", filter="boundary-nodes"),
        "chetn boundary-nodes": dict(boundary_method="chetn", filter="boundary-nodes"),
        "chetn centroid": dict(boundary_method="chetn", filter="centroid"),
    }
    cases = [(label, xyz) for label, xyz, _ in realdata.human_meshes()]
    cases += [(label, make()[0]) for label, make in synthetic.CASES.items()]
    cases += list(realdata.coos_bay_sets())
    for label, xyz in cases:
        for name, options in methods.items():
            if name.startswith("chetn") and xyz.shape[0] > 60000:
                continue  # minutes each, and no rule of the adaptive method in it
            yield f"{label} / {name}", mesh_print(generate_mesh(xyz, **options))
        for ratio in (0.05, 0.2):
            polygon = shapely.concave_hull(shapely.multipoints(xyz[:, :2]), ratio=ratio)
            yield f"{label} / concave {ratio}", mesh_print(mesh_within_boundary(xyz, polygon))


def robustness_group():
    for label, make in synthetic.ROBUSTNESS_CASES.items():
        xyz, _ = make()
        yield f"{label} / adaptive", mesh_print(generate_mesh(xyz))
        yield f"{label} / carve details", carve_print(xyz)
    for label, xyz, _ in realdata.human_meshes():
        yield f"{label} / carve details", carve_print(xyz)
    for width in (60, 150, 300):
        for section in (10, 25, 50, 100, 200):
            for along in (1, 2, 5, 10):
                if section / along < 2 or width / along < 6:
                    continue
                xyz, _ = synthetic.river_sections(float(section), float(along), float(width))
                yield f"sweep {width}/{section}/{along}", mesh_print(generate_mesh(xyz))


def carve_print(xyz) -> str:
    """The carving's keep mask, spacing, carved and repaired masks and isolated nodes."""
    scatter = read_scatter_set(xyz)
    xy = scatter.usable_xy
    tri = triangulate(xy)
    local = xy - xy.mean(axis=0)
    details = {}
    try:  # carve before it became a package (2026-12-18) filled a dict and returned the mask
        keep = carve(local, tri.triangles, neighbours=tri.neighbours, details=details)
        return digest(keep, details["spacing"], details["carved"], details["repaired"], details["isolated"])
    except TypeError:
        carving = carve(local, tri.triangles, neighbours=tri.neighbours)
        return digest(carving.keep, carving.spacing.spacing, carving.carved, carving.repaired, carving.isolated)


def random_group():
    for n in (20_000, 200_000):
        xyz = np.random.default_rng(1).uniform(0, 10_000, (n, 3))
        yield f"uniform random {n}", mesh_print(generate_mesh(xyz))


def quality_group():
    cases = [(label, xyz) for label, xyz, _ in realdata.human_meshes()] + list(realdata.coos_bay_sets())
    for label, xyz in cases:
        soundings = generate_mesh(xyz)
        for mode in ("constant", "data", "depth"):
            yield f"{label} / quality {mode}", mesh_print(quality_mesh(soundings, options=QualityOptions(size_mode=mode)))


def user_group():
    for label, xyz, triangles in realdata.human_meshes():
        values, (x0, y0, cell) = realdata.rasterised(xyz, triangles, 600)
        grid = Grid(values=values, x0=x0, y0=y0, dx=cell, dy=cell, crs=None)
        yield f"{label} / raster NODES=0", mesh_print(raster_mesh(grid))
        yield f"{label} / raster NODES=0 stride 2", mesh_print(raster_mesh(grid, stride=2))
        yield f"{label} / raster NODES=1", mesh_print(raster_mesh(grid, quality=QualityOptions(element_size=8 * cell)))
        from bench_fidelity import domain_of
        from bench_user_data import crossing_lines

        truth = domain_of(xyz[:, :2], triangles)
        land = shapely.difference(shapely.box(*shapely.bounds(truth)).buffer(1000.0), truth)
        yield f"{label} / WATER", mesh_print(generate_mesh(xyz, shoreline=Shoreline(water=truth)))
        yield f"{label} / LAND", mesh_print(generate_mesh(xyz, shoreline=Shoreline(land=land)))
        plain = generate_mesh(xyz)
        size = 4 * float(np.median(np.hypot(*(plain.nodes[plain.triangles[:, 0], :2]
                                              - plain.nodes[plain.triangles[:, 1], :2]).T)))
        yield f"{label} / LAND NODES=1", mesh_print(quality_mesh(generate_mesh(xyz, shoreline=Shoreline(land=land)),
                                                                  options=QualityOptions(element_size=size)))
        lines = crossing_lines(xyz)
        yield f"{label} / breaklines NODES=0", mesh_print(generate_mesh(xyz, breaklines=lines))
        try:
            mesh = quality_mesh(plain, options=QualityOptions(element_size=size), breaklines=lines)
            yield f"{label} / breaklines NODES=1", mesh_print(mesh)
        except ValueError as error:
            yield f"{label} / breaklines NODES=1", f"error: {error}"[:60]


GROUPS = {"boundary": boundary_group, "robustness": robustness_group, "random": random_group,
          "quality": quality_group, "user": user_group}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--groups", default=",".join(GROUPS))
    parser.add_argument("--out", type=Path, help="write the fingerprints to this JSON file")
    parser.add_argument("--against", type=Path, help="compare with the fingerprints of this JSON file")
    args = parser.parse_args()
    if not realdata.REAL_DATA.is_dir():
        print(f"{realdata.REAL_DATA} is absent: only the synthetic cases are fingerprinted")
    earlier = json.loads(args.against.read_text()) if args.against else {}
    found, differ = {}, []
    for group in args.groups.split(","):
        for label, value in GROUPS[group]():
            found[label] = value
            mark = ""
            if label in earlier:
                mark = "  same" if earlier[label] == value else "  DIFFERS"
                if earlier[label] != value:
                    differ.append(label)
            print(f"{value}  {label}{mark}", flush=True)
    if args.out:
        args.out.write_text(json.dumps(found, indent=1, sort_keys=True) + "\n")
    if args.against:
        missing = sorted(set(earlier) - set(found))
        print(f"\n{len(found) - len(differ)} same, {len(differ)} differ, {len(missing)} of the earlier run not made")
        return int(bool(differ))
    return 0


if __name__ == "__main__":
    sys.exit(main())
