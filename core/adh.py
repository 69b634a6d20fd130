"""AdH input files as a read/write pair on :class:`Mesh`: ``write(path, mesh)`` writes the mesh
(``.2dm`` / ``.3dm``), the hotstart (``.hot``), a boundary-condition skeleton (``.bc``) and a
``.prj`` beside the mesh, since 2DM stores no CRS; ``read(path) -> Mesh`` reads a mesh and its
``.prj``.

The rules come from AdH's own readers (see ``docs/adh-format.md`` in the project's shared
material): ids run 1..N with no gaps, elements are counter-clockwise with an area of at least
1e-6 square units, materials are >= 1. Everything is checked before anything is written, and
every file is written to a temporary name and renamed, so a failed run leaves no half file.
In memory, indices are 0-based; on disk, ids are 1-based.
"""

from __future__ import annotations

import os
import re
import uuid
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from .bulk import collector_paused, text_rows
from .mesh import Mesh
from .open_boundaries import KINDS, Kind, OpenBoundary
from .topology import boundary_rings, signed_areas

MIN_ELEMENT_AREA = 1e-6  # AdH: "Improperly numbered triangle" below this (coordinate units squared)
MESH_EXTENSIONS = (".2dm", ".3dm")
IDS_PER_LINE = 10


def _element_list(bad: np.ndarray, limit: int = 5) -> str:
    ids = np.flatnonzero(bad) + 1
    text = ", ".join(str(int(i)) for i in ids[:limit])
    return text + (f" and {ids.size - limit} more" if ids.size > limit else "")


def validate(mesh: Mesh) -> None:
    """Raise ``ValueError`` on anything AdH would reject, naming the element or node and the fix."""
    nodes, triangles, materials = mesh.nodes, mesh.triangles, mesh.materials
    if nodes.ndim != 2 or nodes.shape[1] != 3 or nodes.shape[0] < 3:
        raise ValueError("an AdH mesh needs an (N, 3) node array with at least three nodes")
    if triangles.ndim != 2 or triangles.shape[1] != 3 or triangles.shape[0] == 0:
        raise ValueError("an AdH mesh needs at least one triangle, as an (M, 3) array of node indices")
    if materials.shape != (triangles.shape[0],):
        raise ValueError("give one material number per element")
    if mesh.crs is not None:
        from .crs import is_geographic

        if is_geographic(mesh.crs):
            raise ValueError(
                "the mesh coordinates are in degrees; AdH needs a projected CRS in metres: "
                "reproject (for example to the UTM zone) before exporting"
            )
    if not np.isfinite(nodes).all():
        raise ValueError("some node coordinates or depths are not finite numbers; AdH cannot read them")
    if triangles.min() < 0 or triangles.max() >= nodes.shape[0]:
        raise ValueError("an element refers to a node that does not exist; every element must use nodes of the mesh")
    used = np.zeros(nodes.shape[0], dtype=bool)
    used[triangles.ravel()] = True
    if not used.all():
        # AdH numbers nodes 1..N and stops with 'Ghost node being added after node count!'
        # when one is in no element.
        raise ValueError(f"{int((~used).sum())} node(s) are in no element; AdH needs every node in an element")
    if not np.issubdtype(materials.dtype, np.integer) and not np.array_equal(materials, np.round(materials)):
        raise ValueError("material numbers must be whole numbers")
    if materials.min() < 1:
        raise ValueError(
            f"element(s) {_element_list(materials < 1)} have a material below 1; AdH stops with "
            "'Element material value less than one.': use material numbers from 1"
        )
    area = signed_areas(nodes[:, :2] - nodes[:, :2].mean(axis=0), triangles)
    clockwise = area < 0
    if clockwise.any():
        raise ValueError(
            f"element(s) {_element_list(clockwise)} run clockwise; AdH needs counter-clockwise "
            "node order: swap their second and third nodes"
        )
    tiny = area < MIN_ELEMENT_AREA
    if tiny.any():
        raise ValueError(
            f"element(s) {_element_list(tiny)} have an area under {MIN_ELEMENT_AREA:g} square units "
            "(AdH stops with 'Improperly numbered triangle'); remove near-duplicate nodes, and "
            "make sure the mesh is in metres, not degrees"
        )
    for ring in mesh.rings:
        if ring.size < 2 or ring.min() < 0 or ring.max() >= nodes.shape[0]:
            raise ValueError("a boundary ring must list at least two existing nodes")


def _atomic_write(path: Path, lines: Iterable[str]) -> None:
    """Write ``lines`` to ``path`` through a temporary file in the same folder, then rename."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ValueError(f"cannot write {path}: the folder {folder} does not exist; create it or choose another path")
    # A fresh name opened like any file (mode 0666 less the umask, where mkstemp would give 0600).
    temporary = folder / f".{path.name}.{os.getpid()}.{uuid.uuid4().hex}.tmp"
    try:
        out = open(temporary, "x", encoding="ascii", newline="\n")
    except OSError as error:
        raise ValueError(f"cannot write {path}: {error.strerror}; choose a folder you can write to") from None
    try:
        with out:
            for line in lines:
                out.write(line)
        os.replace(temporary, path)
    except BaseException:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise


def _string_lines(card: str, ids: Sequence[int], name: str) -> List[str]:
    """A node string as ``card`` lines of ten ids, the last id negative, then the name."""
    ids = [int(i) for i in ids]
    lines = []
    for start in range(0, len(ids), IDS_PER_LINE):
        chunk = ids[start : start + IDS_PER_LINE]
        if start + IDS_PER_LINE >= len(ids):
            chunk = chunk[:-1] + [-chunk[-1]]
            lines.append(f"{card} " + " ".join(str(i) for i in chunk) + f" {name}\n")
        else:
            lines.append(f"{card} " + " ".join(str(i) for i in chunk) + "\n")
    return lines


def _safe_name(name: str) -> str:
    """Names are single tokens in 2DM (readers split on white space)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name.strip()) or "mesh"


def ring_names(rings: Sequence[np.ndarray]) -> List[str]:
    """The node-string name of each ring: the outer boundary first, then islands."""
    return [f"{'boundary' if k == 1 else 'island'}_{k}" for k in range(1, len(rings) + 1)]


def mesh_lines(mesh: Mesh, name: str) -> Iterable[str]:
    """The 2DM text: header, ``E3T`` elements, ``ND`` nodes (bed elevation), one ``NS`` per ring."""
    yield "MESH2D\n"
    yield f'MESHNAME "{_safe_name(name)}"\n'
    yield "NUM_MATERIALS_PER_ELEM 1\n"
    ids = mesh.triangles + 1
    yield from text_rows("E3T %d %d %d %d %d\n", mesh.element_ids, ids[:, 0], ids[:, 1], ids[:, 2], mesh.materials)
    yield from text_rows("ND %d %r %r %r\n", np.arange(1, mesh.nodes.shape[0] + 1), mesh.nodes[:, 0], mesh.nodes[:, 1],
                         mesh.bed_elevation)
    for ring, ring_name in zip(mesh.rings, ring_names(mesh.rings)):
        yield from _string_lines("NS", np.r_[ring, ring[:1]] + 1, ring_name)


def adh_paths(mesh_path) -> Dict[str, Path]:
    """The files of one AdH run sharing the mesh file's base name: mesh, hot, bc, prj, faces."""
    mesh_path = Path(mesh_path)
    return {
        "mesh": mesh_path,
        "hot": mesh_path.with_suffix(".hot"),
        "bc": mesh_path.with_suffix(".bc"),
        "prj": mesh_path.with_suffix(".prj"),
        "faces": mesh_path.with_suffix(".faces"),
    }


def shadowing_mesh(path) -> Optional[Path]:
    """The other mesh file of the same base name that AdH 4.31 would read instead of or beside
    ``path`` (it picks ``BASE.3dm`` when both exist), or None."""
    path = Path(path)
    other = path.with_suffix(".3dm" if path.suffix.lower() == ".2dm" else ".2dm")
    return other if other.exists() else None


def write(path, mesh: Mesh, *, water_surface: float = 0.0, name: Optional[str] = None,
          open_boundaries: Sequence[OpenBoundary] = (), duration_s: float = 3600.0,
          time_step: float = 10.0) -> Dict[str, Path]:
    """Write the mesh (``.2dm`` or ``.3dm``), ``.hot``, ``.bc`` and, when the mesh has a CRS,
    ``.prj`` of one AdH run. z in the file is the bed elevation. Beside a ``.3dm`` an empty
    ``.faces`` is written: without it AdH 4.31 takes a ``.3dm`` for a 3D mesh. Everything is
    validated before the first file is written. Returns the paths by kind."""
    path = Path(path)
    if path.suffix.lower() not in MESH_EXTENSIONS:
        raise ValueError(f"the mesh file must end in .2dm or .3dm, not {path.suffix or 'nothing'!r}")
    validate(mesh)
    if not np.isfinite(water_surface):
        raise ValueError("the initial water surface elevation must be a finite number")
    if not (duration_s > 0 and time_step > 0 and np.isfinite(duration_s) and np.isfinite(time_step)):
        raise ValueError("the run duration and the time step must be positive numbers of seconds")
    for boundary in open_boundaries:
        _opening(boundary)
        if boundary.nodes.size < 2 or boundary.nodes.min() < 0 or boundary.nodes.max() >= mesh.nodes.shape[0]:
            raise ValueError(f"open boundary {boundary.name!r} must list at least two nodes of the mesh")
    paths = adh_paths(path)
    prj_text = None
    if mesh.crs is not None:
        from .crs import crs_wkt

        prj_text = crs_wkt(mesh.crs)
    else:
        paths.pop("prj")
    if path.suffix.lower() != ".3dm":
        paths.pop("faces")
    with collector_paused():
        _atomic_write(paths["mesh"], mesh_lines(mesh, name or path.stem))
        _atomic_write(paths["hot"], hotstart_lines(mesh, water_surface))
    _atomic_write(paths["bc"], bc_lines(mesh, open_boundaries, duration_s=duration_s, time_step=time_step))
    if prj_text is not None:
        _atomic_write(paths["prj"], [prj_text + "\n"])
    if "faces" in paths:
        _atomic_write(paths["faces"], [])
    return paths


def parse_2dm(path) -> Tuple[np.ndarray, np.ndarray, np.ndarray, List[Tuple[np.ndarray, str]], str]:
    """The cards of a 2DM/3DM file: ``(nodes (N, 3), triangles (M, 3) 0-based, materials (M,),
    node strings as (0-based ids, name), mesh name)``. ``E4Q`` quads are split in two triangles.

    Node ids may come in any order but must run 1..N with no gaps.
    """
    path = Path(path)
    node_rows: List[Tuple[int, float, float, float]] = []
    elements: List[Tuple[int, int, int, int]] = []
    strings: List[Tuple[np.ndarray, str]] = []
    current: List[int] = []
    name = path.stem
    saw_header = False
    try:
        handle = open(path, encoding="utf-8", errors="replace")
    except OSError as error:
        raise ValueError(f"cannot read {path}: {error.strerror}") from None
    with handle:
        for number, line in enumerate(handle, start=1):
            parts = line.split("#", 1)[0].split()
            if not parts:
                continue
            card = parts[0]
            try:
                if card == "MESH2D":
                    saw_header = True
                elif card == "MESHNAME" and len(parts) > 1:
                    name = " ".join(parts[1:]).strip('"')
                elif card == "ND":
                    node_rows.append((int(parts[1]), float(parts[2]), float(parts[3]), float(parts[4])))
                elif card == "E3T":
                    material = int(float(parts[5])) if len(parts) > 5 else 1
                    elements.append((int(parts[2]), int(parts[3]), int(parts[4]), material))
                elif card == "E4Q":
                    a, b, c, d = (int(v) for v in parts[2:6])
                    material = int(float(parts[6])) if len(parts) > 6 else 1
                    elements.extend([(a, b, c, material), (a, c, d, material)])
                elif card == "NS":
                    for token in parts[1:]:
                        value = int(token) if re.fullmatch(r"-?\d+", token) else None
                        if value is None:
                            break
                        current.append(abs(value))
                        if value < 0:
                            rest = parts[parts.index(token) + 1 :]
                            label = rest[0] if rest else f"string_{len(strings) + 1}"
                            strings.append((np.asarray(current, dtype=np.int64) - 1, label))
                            current = []
                            break
            except (IndexError, ValueError):
                raise ValueError(f"{path}, line {number}: cannot read the {card} card {line.strip()!r}") from None
    if not saw_header and not node_rows:
        raise ValueError(f"{path} is not a 2DM/3DM mesh (no MESH2D line and no ND cards)")
    if not node_rows or not elements:
        raise ValueError(f"{path} has no {'nodes' if not node_rows else 'elements'}; it is not a usable mesh")
    rows = np.asarray(node_rows, dtype=np.float64)
    ids = rows[:, 0].astype(np.int64)
    order = np.argsort(ids, kind="stable")
    ids = ids[order]
    if not np.array_equal(ids, np.arange(1, ids.size + 1)):
        raise ValueError(f"{path}: node ids do not run 1..{ids.size} without gaps or repeats; renumber the nodes")
    element_array = np.asarray(elements, dtype=np.int64)
    triangles = element_array[:, :3] - 1
    if triangles.min() < 0 or triangles.max() >= ids.size:
        raise ValueError(f"{path}: an element uses a node id that is not defined by an ND card")
    return rows[order, 1:4].copy(), triangles, element_array[:, 3].copy(), strings, name


def read(path, crs: Optional[str] = None) -> Mesh:
    """The :class:`Mesh` of a 2DM/3DM file (z: bed elevation), in ``crs`` or else the CRS of the
    ``.prj`` beside it (an authority id where pyproj recognises it, else its WKT), or None."""
    nodes, triangles, materials, _, _ = parse_2dm(path)
    if crs is None:
        from .crs import crs_of_prj

        crs = crs_of_prj(Path(path).with_suffix(".prj"))
    return Mesh(nodes=nodes, triangles=triangles, materials=materials,
                rings=tuple(boundary_rings(nodes[:, :2], triangles)), crs=crs, z_is_depth=False)


def initial_depths(bed_elevation: np.ndarray, water_surface: float = 0.0) -> np.ndarray:
    """``(N,)``: initial depth ``water_surface - bed`` at each node, negative where the bed is above
    the water (AdH's own convention: an exact 0 means "just dry" and drives spurious currents)."""
    return float(water_surface) - np.asarray(bed_elevation, dtype=np.float64)


def hotstart_lines(mesh: Mesh, water_surface: float = 0.0) -> Iterable[str]:
    """The ``.hot`` file: dataset ``ioh``, the initial depth per node in node-id order (negative
    where dry)."""
    depths = initial_depths(mesh.bed_elevation, water_surface)
    yield "DATASET\n"
    yield 'OBJTYPE "mesh2d"\n'
    yield "BEGSCL\n"
    yield f"ND {depths.size}\n"
    yield f"NC {int(mesh.triangles.shape[0])}\n"
    yield 'NAME "ioh"\n'
    yield "TIMEUNITS seconds\n"
    yield "TS 0 0\n"
    yield from text_rows("%r\n", depths)
    yield "ENDDS\n"


def _opening(boundary: OpenBoundary) -> Kind:
    """The kind of an open boundary, which must open its edge string: a string no card uses
    stops AdH at the first time step."""
    kind = KINDS.get(boundary.kind)
    if kind is None or not kind.opens:
        opening = ", ".join(name for name, k in KINDS.items() if k.opens)
        raise ValueError(f"open boundary {boundary.name!r} is of kind {boundary.kind!r}, which opens no edge; "
                         f"an open boundary is one of {opening} (every other edge is a wall without a string)")
    return kind


def bc_lines(mesh: Mesh, open_boundaries: Sequence[OpenBoundary] = (), *, duration_s: float = 3600.0,
             time_step: float = 10.0, manning: float = 0.025, title: str = "AutoMesh") -> List[str]:
    """The ``.bc`` file by AdH 4.31's rules (docs/adh-format.md): every material id from 1 to the
    highest gets its material string (``MTS <material> <string>``, string id = material id) and
    its ``MP`` and ``FR MNG`` cards; each open boundary is an edge string (``EGS``, the edges as
    the elements run them) opened by its card (``NB OVH`` tide, ``NB VEL`` inflow) with its
    series; every other edge is a wall, closed by AdH without a string. A time-step and an
    output series, T0, TF and END close it."""
    top = int(mesh.materials.max())
    end = float(duration_s)
    out = [
        f"! AdH boundary conditions written by {title}: walls closed"
        + (f", {len(open_boundaries)} open boundaries" if open_boundaries else ", still water") + ".\n",
        "! Every string below is used by a card (AdH stops at the first time step otherwise).\n",
        "OP SW2\n", "OP TRN 0\n", "OP BLK 1\n", "OP INC 40\n", "OP PRE 1\n",
        "IP NTL 1e-6\n", "IP ITL 1e-6\n", "IP NIT 10\n", "IP MIT 300\n",
        f"! Material strings: AdH makes every id from 1 to {top} a material; material first, then its string.\n",
    ]
    out += [f"MTS {m} {m}\n" for m in range(1, top + 1)]
    # Series ids: 1 output times, 2 time steps, then a zero series for the velocities of the
    # kinds that set a level, and one per open boundary.
    kinds = [_opening(boundary) for boundary in open_boundaries]
    cards, series = [], []
    next_series = 3
    zero_series = None
    if any(kind.zero_velocities for kind in kinds):
        zero_series, next_series = next_series, next_series + 1
        series.append((zero_series, "zero velocity for the tides", np.array([[0.0, 0.0], [end, 0.0]])))
    for k, (boundary, kind) in enumerate(zip(open_boundaries, kinds)):
        string = top + 1 + k
        ids = (boundary.nodes + 1).tolist()
        out.append(f"! string {string}: {boundary.kind} '{_safe_name(boundary.name)}', {len(ids)} nodes\n")
        out += [f"EGS {a} {b} {string}\n" for a, b in zip(ids[:-1], ids[1:])]
        card, (label, values) = kind.card(boundary, mesh, string, next_series, zero_series)
        cards.append(card)
        series.append((next_series, label, values))
        next_series += 1
    out.append("! Material properties, per material id.\n")
    for m in range(1, top + 1):
        out += [f"MP ML {m} 0\n", f"MP SRT {m} 100\n", f"MP EVS {m} 0.5 0.5 0.5\n"]
    out += ["MP DTL 0.1\n", "MP MUC 1.0\n", "MP MU 1e-6\n", "MP RHO 1000\n", "MP G 9.81\n"]
    out += [f"FR MNG {m} {manning!r}\n" for m in range(1, top + 1)]
    if cards:
        out.append("! Boundary conditions: every edge not opened here is a closed wall.\n")
        out += cards
    else:
        out.append("! Every edge is a closed wall. An open boundary is an EGS string opened by a card, e.g. a tide\n"
                   "! NB OVH <string> <vx series> <vy series> <level series>, an inflow NB VEL <string> <series>.\n")
    out += [
        "! Output times: every 10 minutes from start to end.\n",
        "SERIES AWRITE 1 1 0 0\n",
        f"0 {end!r} 600 0\n",
        "! Time step series.\n",
        "SERIES DT 2 2 0 0\n",
        f"0 {time_step!r}\n",
        f"{end!r} {time_step!r}\n",
    ]
    for number, label, values in series:
        out.append(f"! series {number}: {label}\n")
        out.append(f"SERIES BC {number} {values.shape[0]} 0 0\n")
        out += [f"{t!r} {v!r}\n" for t, v in values.tolist()]
    out += ["TC T0 0 0\n", f"TC TF {end!r} 0\n", "END\n"]
    return out
