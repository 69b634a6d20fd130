"""Gmsh on one water domain, in a process of its own (started by :mod:`.gmsh_mesher`).

    python gmsh_worker.py --version
    python gmsh_worker.py IN.npz OUT.npz

A script, not a module of the package: it needs numpy and gmsh only. Its own process because
Gmsh's Python module installs a signal handler when imported (which raises off the main thread,
where QGIS runs algorithms), keeps one global model (not thread-safe), cannot be interrupted
once meshing has started (a process can be stopped), and brings its own libraries (OpenCASCADE
and more) that need not meet QGIS's in one process.

IN.npz: ``points (p, 2)`` every ring's vertices, ring after ring (not closed); ``ring_sizes (r,)``;
``ring_part (r,)`` the polygon each ring belongs to, its shell first; ``field_points (b, 2)``,
``field_triangles (t, 3)``, ``field_values (b,)``: the element size on a background
triangulation; ``min_size``, ``max_size``, ``algorithm`` (Gmsh's 2D algorithm number),
``threads``; ``line_points (q, 2)``, ``line_sizes (l,)``, ``line_part (l,)``: polylines to
embed in the surface of that polygon (optional).
OUT.npz: ``nodes (N, 2)``, ``triangles (M, 3)`` 0-based. Progress lines go to stdout
("STAGE name"), errors to stderr with exit status 1.
"""

import sys
import time


def _say(*words) -> None:
    print(*words, flush=True)


def _version() -> str:
    import gmsh

    gmsh.initialize([], False)
    try:
        return gmsh.option.getString("General.Version")
    finally:
        gmsh.finalize()


def _size_view(gmsh, points, triangles, values) -> int:
    """A list-based view of the size at the background triangles' corners (Gmsh's list layout:
    per triangle the three x, the three y, the three z, then the three values)."""
    import numpy as np

    data = np.zeros((triangles.shape[0], 12))
    data[:, 0:3] = points[triangles, 0]
    data[:, 3:6] = points[triangles, 1]
    data[:, 9:12] = values[triangles]
    view = gmsh.view.add("size")
    gmsh.view.addListData(view, "ST", triangles.shape[0], data.ravel())
    return view


def _point(geo, point_tags: dict, x, y) -> int:
    key = (float(x), float(y))
    if key not in point_tags:
        point_tags[key] = geo.addPoint(key[0], key[1], 0.0)
    return point_tags[key]


def _add_lines(geo, data, point_tags: dict) -> dict:
    """The polylines to embed as geometry lines, per polygon part; a vertex shared with another
    line (where they cross) or with a ring (where a line meets the shore) is one point."""
    if "line_sizes" not in data.files:
        return {}
    points = data["line_points"]
    embedded = {}
    offset = 0
    for size, part in zip(data["line_sizes"].astype(int), data["line_part"].astype(int)):
        line = points[offset:offset + size]
        offset += size
        tags = [_point(geo, point_tags, x, y) for x, y in line]
        segments = [geo.addLine(a, b) for a, b in zip(tags[:-1], tags[1:]) if a != b]
        embedded.setdefault(int(part), []).extend(segments)
    return embedded


def _mesh(source: str, target: str) -> None:
    import gmsh
    import numpy as np

    data = np.load(source)
    points = data["points"]
    ring_sizes = data["ring_sizes"].astype(int)
    ring_part = data["ring_part"].astype(int)
    gmsh.initialize([], False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.logger.start()
        gmsh.model.add("water")
        geo = gmsh.model.geo
        _say("STAGE geometry")
        loops_of_part = {}
        lines = []
        offset = 0
        point_tags = {}  # one geometry point per position: embedded lines end on ring points
        for size, part in zip(ring_sizes, ring_part):
            ring = points[offset:offset + size]
            offset += size
            tags = [_point(geo, point_tags, x, y) for x, y in ring]
            ring_lines = [geo.addLine(tags[i], tags[(i + 1) % size]) for i in range(size)]
            lines.extend(ring_lines)
            loops_of_part.setdefault(int(part), []).append(geo.addCurveLoop(ring_lines))
        surface_of_part = {part: geo.addPlaneSurface(loops_of_part[part]) for part in sorted(loops_of_part)}
        embedded = _add_lines(geo, data, point_tags)
        geo.synchronize()
        for part, tags in embedded.items():
            gmsh.model.mesh.embed(1, tags, 2, surface_of_part[part])
        lines.extend(tag for tags in embedded.values() for tag in tags)
        # One element per ring segment: the rings were resampled at the element size already,
        # and their vertices become the mesh's boundary nodes exactly.
        for line in lines:
            gmsh.model.mesh.setTransfiniteCurve(line, 2)
        view = _size_view(gmsh, data["field_points"], data["field_triangles"], data["field_values"])
        field = gmsh.model.mesh.field.add("PostView")
        gmsh.model.mesh.field.setNumber(field, "ViewTag", view)
        gmsh.model.mesh.field.setAsBackgroundMesh(field)
        for name, value in (("Mesh.MeshSizeExtendFromBoundary", 0), ("Mesh.MeshSizeFromPoints", 0),
                            ("Mesh.MeshSizeFromCurvature", 0), ("Mesh.MeshSizeMin", float(data["min_size"])),
                            ("Mesh.MeshSizeMax", float(data["max_size"])), ("Mesh.Algorithm", int(data["algorithm"])),
                            ("General.NumThreads", int(data["threads"])),
                            ("Mesh.MaxNumThreads2D", int(data["threads"]))):
            gmsh.option.setNumber(name, value)
        _say("STAGE meshing")
        started = time.perf_counter()
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        _, element_nodes = gmsh.model.mesh.getElementsByType(2)
        _say(f"STAGE meshed {element_nodes.size // 3} {time.perf_counter() - started:.2f}")
    finally:
        gmsh.finalize()
    tags = tags.astype(np.int64)
    index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index[tags] = np.arange(tags.size)
    triangles = index[element_nodes.astype(np.int64)].reshape(-1, 3)
    used = np.zeros(tags.size, dtype=bool)
    used[triangles.ravel()] = True
    renumber = np.cumsum(used) - 1  # drop geometry points that are in no triangle
    nodes = coords.reshape(-1, 3)[used, :2]
    np.savez(target, nodes=nodes, triangles=renumber[triangles])


def main(argv) -> int:
    try:
        if argv[1:] == ["--version"]:
            _say(_version())
        elif len(argv) == 3:
            _mesh(argv[1], argv[2])
        else:
            sys.stderr.write("usage: gmsh_worker.py --version | IN.npz OUT.npz\n")
            return 2
    except ImportError as error:
        sys.stderr.write(f"cannot import {error.name or 'gmsh'}: {error}\n")
        return 3
    except Exception as error:  # report Gmsh's own words to the caller, never a traceback
        sys.stderr.write(f"{str(error).strip() or type(error).__name__}\n")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
