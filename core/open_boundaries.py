"""Open boundaries of an AdH run: lines the user draws along the mesh edge, snapped to a run of
boundary-ring nodes, with the kind of condition and its time series.

Every kind lives in one table, :data:`KINDS`: the fields a line of it reads, how its series is
made, and how the ``.bc`` writer opens its edge string (see the project's docs/adh-format.md:
each way was run in AdH 4.31). The adapter's field list (:data:`FIELDS`) and the help text
(:func:`kinds_help`) are read from it; a kind not in it is refused. Every edge no line opens is
a wall, which AdH closes without any card.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
import shapely
from scipy.spatial import cKDTree

from .mesh import Mesh

M2_PERIOD_HOURS = 12.4206  # the principal lunar semi-diurnal tide
TIDE_SAMPLES_PER_PERIOD = 48  # a tide series point every period / 48 (15.5 minutes for M2)
SNAP_EDGES = 2  # without a snap tolerance, a line's ends snap to a ring node within this many of its boundary edges


@dataclass(frozen=True)
class OpenBoundary:
    """``kind`` (a key of :data:`KINDS` that opens its edges); ``nodes (k,) int64``: mesh nodes
    along the boundary, k >= 2, consecutive ones joined by a boundary edge, in the direction the
    elements run their edges (the mesh on the left); ``series (s, 2)``: time (s) and the value
    its kind states (the water level (m) of a tide, the total discharge (m^3/s, positive into
    the mesh) of an inflow); ``name``."""

    kind: str
    nodes: np.ndarray
    series: np.ndarray
    name: str = ""
    drawn_length: float = math.nan

    def length(self, mesh: Mesh) -> float:
        """The length of the string along its edges, in the mesh's units."""
        xy = mesh.nodes[self.nodes, :2]
        return float(np.hypot(*np.diff(xy, axis=0).T).sum())

    def describe(self, mesh: Mesh) -> str:
        """Which boundary run the line took, for the log: a check that needs no picture."""
        (x0, y0), (x1, y1) = mesh.nodes[self.nodes[[0, -1]], :2]
        drawn = f" (the line drawn: {self.drawn_length:,.0f} m)" if math.isfinite(self.drawn_length) else ""
        return (f"open boundary {self.name!r}: {self.kind} on {self.nodes.size} boundary nodes, "
                f"{self.length(mesh):,.0f} m{drawn}, from node {self.nodes[0] + 1} at ({x0:.1f}, {y0:.1f}) "
                f"to node {self.nodes[-1] + 1} at ({x1:.1f}, {y1:.1f})")


def tide_series(amplitude: float, period_hours: float = M2_PERIOD_HOURS, phase_degrees: float = 0.0,
                level: float = 0.0, duration_s: float = 3600.0) -> np.ndarray:
    """``(s, 2)``: a sine tide ``level + amplitude * sin(2 pi t / period + phase)`` sampled every
    period / TIDE_SAMPLES_PER_PERIOD from 0 to past ``duration_s``."""
    if not (period_hours > 0 and math.isfinite(period_hours)):
        raise ValueError(f"the tide period must be a positive number of hours, not {period_hours!r}")
    for name, value in (("amplitude", amplitude), ("phase", phase_degrees), ("level", level)):
        if not math.isfinite(value):
            raise ValueError(f"the tide {name} must be a number, not {value!r}")
    period = period_hours * 3600.0
    step = period / TIDE_SAMPLES_PER_PERIOD
    times = np.arange(0.0, duration_s + step, step)
    return np.column_stack([times, level + amplitude * np.sin(2 * math.pi * times / period + math.radians(phase_degrees))])


def constant_series(value: float, duration_s: float = 3600.0) -> np.ndarray:
    """``(2, 2)``: ``value`` from 0 to ``duration_s``."""
    if not math.isfinite(value):
        raise ValueError(f"the value of a constant series must be a number, not {value!r}")
    return np.array([[0.0, value], [float(duration_s), value]])


def read_series(path, duration_s: Optional[float] = None) -> np.ndarray:
    """``(s, 2)``: a time series from a CSV file of rows ``time (s), value`` (comma, semicolon,
    tab or space separated; a header line is skipped), checked: numbers, at least two rows, time
    increasing, covering ``duration_s`` when given."""
    path = Path(path)
    try:
        text = path.read_text(errors="replace")
    except OSError as error:
        raise ValueError(f"cannot read the series file {path}: {error.strerror}") from None
    dialect = csv.Sniffer().sniff(text[:2048], delimiters=",; \t") if text.strip() else csv.excel
    rows = []
    for number, row in enumerate(csv.reader(text.splitlines(), dialect), start=1):
        cells = [cell.strip() for cell in row if cell.strip()]
        if not cells:
            continue
        try:
            rows.append((float(cells[0]), float(cells[1])))
        except (ValueError, IndexError):
            if rows or number > 1:
                raise ValueError(f"{path}, line {number}: expected 'time, value' numbers, got {','.join(row)!r}") from None
    series = np.asarray(rows, dtype=np.float64).reshape(-1, 2)
    if series.shape[0] < 2:
        raise ValueError(f"the series file {path} needs at least two rows of 'time (s), value'")
    if not np.isfinite(series).all() or (np.diff(series[:, 0]) <= 0).any():
        raise ValueError(f"the series file {path} must have increasing times and finite values")
    if duration_s is not None and (series[0, 0] > 0 or series[-1, 0] < duration_s):
        raise ValueError(f"the series file {path} covers {series[0, 0]:g} to {series[-1, 0]:g} s but the run "
                         f"lasts 0 to {duration_s:g} s; extend the series or shorten the run")
    return series


def snap_to_boundary(mesh: Mesh, line: np.ndarray, tolerance: float = 0.0) -> np.ndarray:
    """``(k,) int64``: the run of boundary-ring nodes that a line ``(p, 2)`` drawn along the mesh
    edge covers, in the direction the elements run their edges.

    The run goes from the ring node nearest the line's first vertex to the one nearest its last,
    the way round the ring that stays closer to the line. The two ends must lie within
    ``tolerance`` of a ring node, or, for 0, within SNAP_EDGES boundary edges there (so a line drawn by
    eye along a graded boundary snaps to it); of several rings, the nearest one is taken. The
    line and the run must then follow each other that closely all along: a line whose middle
    strays into the mesh, or a run that goes where the line does not, is refused.
    """
    line = np.asarray(line, dtype=np.float64)[:, :2]
    geometry = shapely.LineString(line)
    best = None
    for ring in mesh.rings:
        xy = mesh.nodes[ring, :2]
        edges = np.hypot(*(np.roll(xy, -1, axis=0) - xy).T)  # edge i runs from node i to i + 1
        reach = np.full(ring.size, float(tolerance)) if tolerance > 0 else SNAP_EDGES * np.maximum(edges, np.roll(edges, 1))
        ends = []
        for vertex in (line[0], line[-1]):
            distance = np.hypot(*(xy - vertex).T)
            k = int(np.argmin(distance))
            ends.append((k, distance[k], reach[k]))
        (a, da, ra), (b, db, rb) = ends
        if da > ra or db > rb or a == b:
            continue
        forward = np.arange(a, a + (b - a) % ring.size + 1) % ring.size
        backward = np.arange(a, a - (a - b) % ring.size - 1, -1) % ring.size
        runs = [(float(shapely.distance(geometry, shapely.points(xy[run])).mean()), k, run)
                for k, run in enumerate((forward, backward))]
        spread, _, run = min(runs, key=lambda entry: entry[:2])
        score = (da + db, spread)
        if best is None or score < best[0]:
            best = (score, ring[run], run is forward, xy[run], reach[run])
    if best is None:
        raise ValueError(f"an OPEN_BOUNDARIES line does not start and end near the mesh boundary (within {SNAP_EDGES} "
                         "boundary edges of different boundary nodes); draw it along the mesh edge, or give a larger "
                         "snap tolerance")
    _, nodes, with_ring, run_xy, run_reach = best
    _check_follows(geometry, run_xy, run_reach)
    # Rings run clockwise round the mesh; its elements run their boundary edges the other way.
    return nodes[::-1].copy() if with_ring else nodes.copy()


def _check_follows(line, run_xy: np.ndarray, reach: np.ndarray) -> None:
    """A ``ValueError`` where the drawn ``line`` and the boundary run it snapped to (nodes
    ``run_xy (k, 2)``, each allowed ``reach (k,)``) part by more than the reach: points of the
    line (every half boundary edge) far from the run, or run nodes far from the line."""
    run = shapely.LineString(run_xy)
    step = 0.5 * float(np.median(np.hypot(*np.diff(run_xy, axis=0).T)))
    samples = shapely.get_coordinates(shapely.segmentize(line, max(step, 1e-9 * max(line.length, 1.0))))
    allowed = reach[cKDTree(run_xy).query(samples[:, :2])[1]]
    off_line = shapely.distance(run, shapely.points(samples)) - allowed
    off_run = shapely.distance(line, shapely.points(run_xy)) - reach
    worst_line, worst_run = int(np.argmax(off_line)), int(np.argmax(off_run))
    if off_line[worst_line] <= 0 and off_run[worst_run] <= 0:
        return
    if off_line[worst_line] >= off_run[worst_run]:
        where, limit = samples[worst_line], allowed[worst_line]
    else:
        where, limit = run_xy[worst_run], reach[worst_run]
    gap = max(off_line[worst_line], off_run[worst_run]) + limit
    raise ValueError(f"the line and the boundary run it snapped to ({run_xy.shape[0]} nodes, {run.length:,.0f} m) are "
                     f"{gap:,.0f} m apart at ({where[0]:.1f}, {where[1]:.1f}), more than the snap tolerance there "
                     f"({limit:,.0f} m); draw the line along the mesh edge (the boundary output shows where it is), "
                     "or give a larger SNAP_TOLERANCE")


class _Numbers:
    """The numeric fields of one line's ``spec``, read with errors that name the line."""

    def __init__(self, spec: dict, number: int, kind: str) -> None:
        self.spec, self.where = spec, f"line {number} ({kind})"

    def get(self, key: str, default=None):
        value = self.spec.get(key)
        if value is None or (isinstance(value, str) and not value.strip()):
            return default
        try:
            return float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{self.where}: the {key} {value!r} is not a number") from None


def _tide(numbers: _Numbers, duration_s: float, water_surface: float) -> np.ndarray:
    amplitude = numbers.get("amplitude")
    if amplitude is None:
        raise ValueError(f"{numbers.where} has neither an amplitude nor a series; give the tide's amplitude in "
                         "metres (field 'amplitude') or a CSV series of time, level (field 'series')")
    return tide_series(amplitude, numbers.get("period", M2_PERIOD_HOURS), numbers.get("phase", 0.0),
                       numbers.get("level", water_surface), duration_s)


def _inflow(numbers: _Numbers, duration_s: float, water_surface: float) -> np.ndarray:
    discharge = numbers.get("discharge")
    if discharge is None:
        raise ValueError(f"{numbers.where} has neither a discharge nor a series; give the inflow in m3/s "
                         "(field 'discharge') or a CSV series of time, discharge (field 'series')")
    return constant_series(discharge, duration_s)


def _tide_card(boundary: OpenBoundary, mesh: Mesh, string: int, series: int, zero: Optional[int]):
    return (f"NB OVH {string} {zero} {zero} {series}\n",
            (f"water level (m) of the tide on string {string}", boundary.series))


def _inflow_card(boundary: OpenBoundary, mesh: Mesh, string: int, series: int, zero: Optional[int]):
    length = boundary.length(mesh)
    unit = np.column_stack([boundary.series[:, 0], boundary.series[:, 1] / length])
    return (f"NB VEL {string} {series}\n",
            (f"unit discharge (m^2/s, + into the mesh) on string {string}: the discharge over its {length:.1f} m", unit))


@dataclass(frozen=True)
class Kind:
    """One kind of open boundary. ``fields``: (field, what it holds) of a line of it, besides
    ``kind``, ``name`` and ``series`` (a CSV of time in s and the value); ``value``: what its
    series holds; ``written_as``: its ``.bc`` card, for the help text. ``series(numbers,
    duration_s, water_surface)`` makes its series from the fields (a line with ``series``
    reads the CSV instead); ``card(boundary, mesh, string, series id, zero-velocity series id)``
    gives its card line and its series entry ``(label, (s, 2) values)``. A wall has neither: it
    is what every edge no line opens is."""

    name: str
    value: str
    fields: Tuple[Tuple[str, str], ...]
    written_as: str
    series: Optional[Callable[[_Numbers, float, float], np.ndarray]] = None
    card: Optional[Callable] = None
    zero_velocities: bool = False

    @property
    def opens(self) -> bool:
        return self.card is not None


KINDS: Dict[str, Kind] = {kind.name: kind for kind in (
    Kind("tide", "water level (m)",
         (("amplitude", "m"), ("period", f"hours, default {round(M2_PERIOD_HOURS, 2):g}: M2"),
          ("phase", "degrees, default 0"), ("level", "m, default WATER_SURFACE")),
         "NB OVH <string> <zero> <zero> <level series>: the water level, zero velocities; a sine is sampled every "
         f"period / {TIDE_SAMPLES_PER_PERIOD}", _tide, _tide_card, zero_velocities=True),
    Kind("inflow", "discharge (m3/s, positive into the mesh)", (("discharge", "m3/s, positive into the mesh"),),
         "NB VEL <string> <series>: unit discharge, the discharge over the string's length (m2/s)", _inflow,
         _inflow_card),
    Kind("wall", "", (), "nothing: a closed wall, as every edge no line covers"),
)}
FIELDS = ("kind", "name", *dict.fromkeys(f for kind in KINDS.values() for f, _ in kind.fields), "series")


def kinds_help() -> str:
    """One line per kind: its fields and how it is written, for help texts."""
    lines = []
    for kind in KINDS.values():
        fields = ", ".join(f"'{name}' ({what})" for name, what in kind.fields)
        reads = f"{fields}, or 'series' (a CSV of time s, {kind.value})" if kind.fields else "no field"
        lines.append(f"{kind.name}: {reads}; written as {kind.written_as}")
    return "\n".join(lines)


def kind_of(spec: dict, number: int) -> Kind:
    """The :class:`Kind` of line ``number``'s ``spec``; a clear error for a missing or unknown one."""
    name = str(spec.get("kind") or "").strip().lower()
    if name not in KINDS:
        given = f"the kind {spec.get('kind')!r}" if name else "no kind"
        raise ValueError(f"line {number} of OPEN_BOUNDARIES has {given}; set its field 'kind' to one of "
                         f"{', '.join(KINDS)}")
    return KINDS[name]


def make_open_boundaries(mesh: Mesh, lines: Sequence[np.ndarray], specs: Sequence[dict], *,
                         tolerance: float = 0.0, duration_s: float = 3600.0,
                         water_surface: float = 0.0) -> List[OpenBoundary]:
    """The open boundaries of ``lines`` (``(p, 2)`` each, in the mesh's CRS) with their ``specs``
    (one dict per line: ``kind``, a key of :data:`KINDS`, and the fields that kind reads, or
    ``series`` (a CSV path); ``name``). Walls are left out: AdH closes every edge no card opens.
    Two lines may not cover the same boundary edge."""
    boundaries: List[OpenBoundary] = []
    taken = {}
    for number, (line, spec) in enumerate(zip(lines, specs), start=1):
        kind = kind_of(spec, number)
        if not kind.opens:
            continue
        label = spec.get("name") or f"{kind.name}_{number}"
        try:
            nodes = snap_to_boundary(mesh, line, tolerance)
        except ValueError as error:
            raise ValueError(f"line {number} ({kind.name}): {error}") from None
        for a, b in zip(nodes[:-1].tolist(), nodes[1:].tolist()):
            edge = (min(a, b), max(a, b))
            if edge in taken:
                raise ValueError(f"lines {taken[edge]} and {number} of OPEN_BOUNDARIES both cover the boundary edge "
                                 f"between nodes {a + 1} and {b + 1}; an edge takes one condition: shorten one line")
            taken[edge] = number
        series = read_series(spec["series"], duration_s) if spec.get("series") else \
            kind.series(_Numbers(spec, number, kind.name), duration_s, water_surface)
        drawn = float(shapely.LineString(np.asarray(line, dtype=np.float64)[:, :2]).length)
        boundaries.append(OpenBoundary(kind.name, nodes, series, label, drawn))
    return boundaries
