"""The quality mesher: Gmsh's Frontal-Delaunay on the water domain, sized by a size grid, run in
a process of its own (:mod:`.gmsh_worker` says why), so that a run can be cancelled at any time.

Gmsh (GPL-2-or-later with linking exceptions) is optional: ``pip install gmsh`` (its wheels
bring their own libraries), or ``python3-gmsh`` on Debian and Ubuntu. :func:`gmsh_version` says whether it can run.

A big mesh is cut into vertical strips (:mod:`.strips`), one Gmsh process per core: Gmsh's
Frontal-Delaunay meshes one surface on one core, about 16,000 elements a second here.
"""

from __future__ import annotations

import functools
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from typing import List, Optional, Sequence, Tuple

import numpy as np
import shapely

from ..progress import Cancelled, Progress, as_progress
from ..tasks import local_cores
from .sizing import SizeField
from .strips import joined, strips

WORKER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "gmsh_worker.py")
INSTALL_HINT = ("install Gmsh into the Python QGIS runs: `python3 -m pip install gmsh` (on Windows in the OSGeo4W "
                "Shell; on Debian and Ubuntu `sudo apt install python3-gmsh` also works), then restart QGIS")
FRONTAL_DELAUNAY = 6  # Gmsh's 2D algorithm: the best-shaped triangles of its 2D meshers
ELEMENTS_PER_SECOND = 16_000.0  # Gmsh's Frontal-Delaunay on this project's VM (1M in 63 s), for the progress estimate
MAX_ELEMENTS = 20_000_000  # beyond this a run takes hours and tens of GB: refuse with advice
PARALLEL_FROM = 200_000  # elements from which the domain is cut into strips meshed on several cores
MAX_WORKERS = 4
SPLIT_FROM = 2_000_000  # elements from which the strips are STRIP_ELEMENTS each, however many cores
STRIP_ELEMENTS = 500_000  # Gmsh's Frontal-Delaunay peaks at about 0.6 GB for this many
STALL_FACTOR = 10.0  # a run this many times longer than expected (and over STALL_SECONDS) has stalled
STALL_SECONDS = 120.0


def worker_python() -> str:
    """The Python interpreter to run the worker with: ``AUTOMESH_PYTHON`` where set, else this
    interpreter (inside QGIS ``sys.executable`` is QGIS itself, so the Python beside it)."""
    chosen = os.environ.get("AUTOMESH_PYTHON")
    if chosen:
        return chosen
    name = os.path.basename(sys.executable or "").lower()
    if name.startswith("python"):
        return sys.executable
    here = os.path.dirname(sys.executable or "")
    candidates = [os.path.join(prefix, *tail) for prefix in (sys.exec_prefix, sys.base_exec_prefix, here)
                  for tail in (("bin", "python3"), ("python3",), ("python.exe",), ("python3.exe",))]
    for candidate in candidates:
        if os.path.isfile(candidate):
            return candidate
    return shutil.which("python3") or shutil.which("python") or "python3"


def _environment() -> dict:
    """The worker sees the packages this process sees (a venv, QGIS's own site folders)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p and os.path.isdir(p))
    return env


def _run(arguments: List[str], **kwargs) -> subprocess.Popen:
    flags = getattr(subprocess, "CREATE_NO_WINDOW", 0)  # no console window flashing up on Windows
    return subprocess.Popen([worker_python(), WORKER, *arguments], env=_environment(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, creationflags=flags, **kwargs)


@functools.lru_cache(maxsize=1)
def gmsh_version() -> Tuple[Optional[str], str]:
    """``(version, reason)``: Gmsh's version where the worker can run it, else None and why."""
    try:
        process = _run(["--version"])
        out, err = process.communicate(timeout=120)
    except (OSError, subprocess.TimeoutExpired) as error:
        return None, f"cannot start {worker_python()} ({error})"
    if process.returncode == 0 and out.strip():
        return out.strip().splitlines()[-1], ""
    return None, (err.strip().splitlines() or ["Gmsh did not start"])[-1]


def require_gmsh() -> str:
    """Gmsh's version, or a ``ValueError`` that says how to install it."""
    version, reason = gmsh_version()
    if version is None:
        raise ValueError(f"the quality mesh (NODES=1) needs Gmsh, which is not available ({reason}); {INSTALL_HINT}")
    return version


def estimated_elements(size: SizeField, domain) -> float:
    """How many triangles ``size`` asks for over ``domain``: each background triangle whose
    centroid is in the water holds its area over that of an equilateral triangle of its size."""
    return float(size.element_density(domain)[1].sum() / (0.25 * np.sqrt(3.0)))


def _rings(domain, centre: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(points (p, 2), ring_sizes (r,), ring_part (r,))`` of the polygons of ``domain``,
    shells counter-clockwise and holes clockwise, shifted by ``centre``, not closed."""
    chunks, sizes, parts = [], [], []
    for part_index, part in enumerate(getattr(domain, "geoms", [domain])):
        part = shapely.orient_polygons(part) if hasattr(shapely, "orient_polygons") else shapely.geometry.polygon.orient(part)
        for ring in [part.exterior, *part.interiors]:
            coords = np.asarray(ring.coords)[:-1, :2] - centre
            chunks.append(coords)
            sizes.append(coords.shape[0])
            parts.append(part_index)
    return np.concatenate(chunks), np.asarray(sizes), np.asarray(parts)


def _line_arrays(domain, lines: Sequence[np.ndarray], centre: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(points (p, 2), line_sizes (l,), line_part (l,))`` of the lines to embed, shifted by
    ``centre``, each with the index of the polygon of ``domain`` that holds it."""
    if not lines:
        return np.zeros((0, 2)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    parts = list(getattr(domain, "geoms", [domain]))
    owner = []
    for line in lines:
        middle = shapely.Point(line[line.shape[0] // 2, :2])
        inside = [k for k, part in enumerate(parts) if part.intersects(middle)]
        owner.append(inside[0] if inside else -1)
    keep = [k for k, o in enumerate(owner) if o >= 0]
    points = np.concatenate([lines[k][:, :2] - centre for k in keep]) if keep else np.zeros((0, 2))
    return points, np.array([lines[k].shape[0] for k in keep], dtype=np.int64), np.array([owner[k] for k in keep],
                                                                                        dtype=np.int64)


def mesh_domain(domain, size: SizeField, *, min_size: float, max_size: float,
                progress: Optional[Progress] = None, threads: int = 1,
                lines: Sequence[np.ndarray] = (), runner=None) -> Tuple[np.ndarray, np.ndarray]:
    """``(nodes (N, 2), triangles (M, 3))``: Gmsh's quality mesh of ``domain`` (a shapely
    (Multi)Polygon whose ring vertices are spaced at the element size: they become the
    boundary nodes, one element edge per ring segment), sized by ``size``. ``lines``: ``(k, 2+)``
    polylines inside the domain, their vertices spaced at the element size, embedded: each
    segment becomes one element edge. ``runner``: a :class:`..tasks.Runner` whose workers mesh
    the strips (Dask: each strip a task running its own Gmsh process), else one Gmsh process
    per strip here."""
    progress = as_progress(progress)
    require_gmsh()
    expected = estimated_elements(size, domain)
    if expected > MAX_ELEMENTS:
        raise ValueError(f"the chosen element size asks for about {expected / 1e6:.0f} million elements "
                         f"(more than {MAX_ELEMENTS / 1e6:.0f} million); give a larger ELEMENT_SIZE or MIN_SIZE")
    west, south, east, north = shapely.bounds(domain)
    centre = np.array([0.5 * (west + east), 0.5 * (south + north)])
    pieces_count = strip_count(expected) if not lines else 1
    split = strips(domain, size, pieces_count) if pieces_count > 1 else None
    pieces, cuts = split if split else (None, [])
    jobs = []
    for piece in pieces or [[domain]]:
        polygon = piece[0] if len(piece) == 1 else shapely.MultiPolygon(piece)
        points, ring_sizes, ring_part = _rings(polygon, centre)
        line_points, line_sizes, line_part = _line_arrays(polygon, lines, centre)
        jobs.append(dict(points=points, ring_sizes=ring_sizes, ring_part=ring_part, line_points=line_points,
                         line_sizes=line_sizes, line_part=line_part, min_size=min_size, max_size=max_size,
                         algorithm=FRONTAL_DELAUNAY, threads=threads))
    field = dict(field_points=size.points - centre, field_triangles=size.triangles, field_values=size.values)
    share = expected / len(jobs)
    started = time.perf_counter()
    if runner is not None and runner.uses_dask and len(jobs) > 1:
        token = runner.cancel_token()
        meshes = runner.map(functools.partial(mesh_piece, expected=share, token=token), jobs, progress, shared=field,
                            expected_seconds=max(share / ELEMENTS_PER_SECOND, 1.0) * math.ceil(len(jobs) / runner.workers))
        where = runner.description
    else:
        meshes = _mesh_here(jobs, field, progress, share)
        where = f"{len(jobs)} Gmsh process{'es' if len(jobs) > 1 else ''} here"
    if len(jobs) > 1:
        progress.report(0.99, f"Gmsh: {len(jobs)} strips of about {share:,.0f} elements on {where}, "
                              f"{time.perf_counter() - started:.1f} s")
    meshes = [(nodes + centre, triangles) for nodes, triangles in meshes]
    if len(meshes) == 1:
        return meshes[0]
    return joined(meshes, cuts)


def strip_count(expected: float) -> int:
    """How many strips a mesh of ``expected`` elements is cut into: one per core (at most
    MAX_WORKERS) from PARALLEL_FROM elements, and from SPLIT_FROM one per STRIP_ELEMENTS, so that
    no Gmsh process outgrows a worker's memory; never the cluster's size, so that a mesh is the
    same on one worker as on many."""
    if expected < PARALLEL_FROM:
        return 1
    if expected < SPLIT_FROM:
        return max(1, min(local_cores(), MAX_WORKERS))
    return int(math.ceil(expected / STRIP_ELEMENTS))


def _mesh_here(jobs: List[dict], field: dict, progress: Progress, share: float) -> List[Tuple[np.ndarray, np.ndarray]]:
    """The meshes of ``jobs`` (with the size ``field``), one Gmsh process per job on this machine,
    at most one per core (and MAX_WORKERS) at a time: from SPLIT_FROM elements there are more
    strips than that, and each Gmsh process holds its strip's memory."""
    at_once = max(1, min(local_cores(), MAX_WORKERS))
    meshes = []
    with tempfile.TemporaryDirectory(prefix="automesh-gmsh-") as folder:
        for first in range(0, len(jobs), at_once):
            batch = jobs[first:first + at_once]
            paths = []
            for k, job in enumerate(batch, start=first):
                source, target = os.path.join(folder, f"in{k}.npz"), os.path.join(folder, f"out{k}.npz")
                np.savez(source, **job, **field)
                paths.append((source, target))
            processes = [_run([source, target], cwd=folder) for source, target in paths]
            _wait(processes, progress.step(first / len(jobs), (first + len(batch)) / len(jobs)), share)
            for _, target in paths:
                data = np.load(target)
                meshes.append((data["nodes"], data["triangles"].astype(np.int64)))
    return meshes


def mesh_piece(job: dict, field: dict, expected: float, token: Optional[str]) -> Tuple[np.ndarray, np.ndarray]:
    """One strip meshed by a Gmsh process of its own, on the worker that runs this (a Dask task):
    stopped when the run behind ``token`` is cancelled or stalls. ``(nodes, triangles)``, shifted."""
    from ..tasks import cancel_poll

    return _mesh_here([job], field, Progress(is_cancelled=cancel_poll(token)), expected)[0]


def _wait(processes: List[subprocess.Popen], progress: Progress, expected: float) -> None:
    """Follow the workers to their end, reporting an estimated fraction (from the expected
    element count of each) and stopping them all when the run is cancelled or has stalled
    (STALL_FACTOR times the expected time, and at least STALL_SECONDS)."""
    import threading

    errors: List[List[str]] = [[] for _ in processes]
    readers = []
    for process, said in zip(processes, errors):
        readers.append(threading.Thread(target=lambda p=process: list(p.stdout), daemon=True))
        readers.append(threading.Thread(target=lambda p=process, e=said: e.extend(p.stderr), daemon=True))
    for reader in readers:
        reader.start()
    started = time.perf_counter()
    seconds = max(expected / ELEMENTS_PER_SECOND, 1.0)

    def close() -> None:
        for reader in readers:
            reader.join()
        for process in processes:
            process.stdout.close()
            process.stderr.close()

    limit = max(STALL_FACTOR * seconds, STALL_SECONDS)

    def stop() -> None:
        for process in processes:
            process.kill()
            process.wait()
        close()

    try:
        while True:
            running = [process for process in processes if process.poll() is None]
            if not running:
                break
            try:  # back as soon as a process ends (a sleep of 0.25 s cost 0.125 s a mesh on average)
                running[0].wait(timeout=0.25)
            except subprocess.TimeoutExpired:
                pass
            elapsed = time.perf_counter() - started
            progress.report(min(0.95, elapsed / seconds))
            if elapsed > limit:
                # Gmsh can loop for ever on some embedded lines (seen with breaklines crossing
                # many thin land strips): stop it rather than hang a script.
                stop()
                raise ValueError(f"Gmsh had not finished meshing after {elapsed:.0f} s (about {seconds:.0f} s "
                                 f"expected for {expected:.0f} elements) and was stopped; it can stall where "
                                 "BREAKLINES cross many narrow strips of land: try without BREAKLINES, with "
                                 "fewer or simpler lines, or another ELEMENT_SIZE")
    except Cancelled:
        stop()
        raise
    close()
    for process, said in zip(processes, errors):
        if process.returncode != 0:
            lines = [line.strip() for line in said if line.strip()]
            detail = lines[-1] if lines else f"exit status {process.returncode}"
            raise ValueError(f"Gmsh could not mesh the water domain ({detail}); check the boundary for rings that "
                             "touch or cross, or give a smaller MIN_SIZE")
