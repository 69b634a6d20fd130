"""The Delaunay engines behind one function: PythonCDT where it is installed, scipy's Qhull otherwise.

PythonCDT (``pip install pythoncdt``, MPL-2.0; Python bindings of the C++ CDT library) is about
six times faster than Qhull on a million points, uses exact predicates, releases the GIL, and
also does constrained edges and Delaunay refinement. scipy's Qhull ships with every QGIS, so the
plugin works without PythonCDT. Both get the same distinct points in the same canonical order
(see :func:`..triangulate.triangulate`), so they give the same triangles up to the choice among
cocircular points.
"""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np

ENGINES = ("auto", "pythoncdt", "qhull")
INSTALL_HINT = "pip install pythoncdt"  # into QGIS's Python (OSGeo4W shell, or the QGIS Python console's pip)
BREAKLINES_NEED_PYTHONCDT = ("BREAKLINES in a soundings-as-nodes mesh (NODES=0) need PythonCDT, which is not "
                             f"installed: {INSTALL_HINT} (into QGIS's Python), or use NODES=1 (Gmsh)")


def pythoncdt_version() -> Optional[str]:
    """The installed PythonCDT version, or None when it cannot be imported."""
    try:
        import pythoncdt
    except ImportError:
        return None
    return getattr(pythoncdt, "__version__", "?")


def resolve(engine: str = "auto") -> str:
    """``"pythoncdt"`` or ``"qhull"``: the engine that will run for ``engine``."""
    if engine not in ENGINES:
        raise ValueError(f"unknown triangulation engine {engine!r}; choose one of {', '.join(ENGINES)}")
    if engine == "auto":
        return "pythoncdt" if pythoncdt_version() else "qhull"
    if engine == "pythoncdt" and not pythoncdt_version():
        raise ValueError(f"the PythonCDT engine is not installed; install it with: {INSTALL_HINT}")
    return engine


def require_constraints(engine: str) -> None:
    """A ``ValueError`` saying how to get PythonCDT when ``engine`` cannot constrain edges."""
    if resolve(engine) != "pythoncdt":
        raise ValueError(BREAKLINES_NEED_PYTHONCDT)


def describe(engine: str) -> str:
    """A log phrase naming the engine that ran (and, for Qhull, how to get the faster one)."""
    if engine == "pythoncdt":
        return f"PythonCDT {pythoncdt_version()}"
    hint = "" if pythoncdt_version() else f"; {INSTALL_HINT} makes this step about 6x faster"
    return f"scipy Qhull{hint}"


def delaunay(points: np.ndarray, engine: str) -> Tuple[np.ndarray, np.ndarray]:
    """``(triangles (m, 3) int64, neighbours (m, 3) int64)`` of the Delaunay triangulation of
    ``points (n, 2)`` (distinct, centred). Triangles run counter-clockwise; ``neighbours[t, k]``
    is the triangle across the edge opposite corner ``k``, -1 on the outside. Raises
    ``ValueError`` when the points span no area."""
    if engine == "pythoncdt":
        triangles, neighbours = _pythoncdt(points)
    else:
        triangles, neighbours = _qhull(points)
    if triangles.shape[0] == 0:
        raise ValueError(
            "the triangulation failed: the nodes are (nearly) all on one line or coincide; check the coordinates")
    return triangles, neighbours


def _pythoncdt(points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    try:
        triangles, neighbours, _ = _cdt(points)
    except RuntimeError as error:
        raise ValueError(f"the triangulation failed ({str(error).splitlines()[0]}); check the coordinates") from None
    return triangles, neighbours


def _cdt(points: np.ndarray, edges: Optional[np.ndarray] = None, inside_rings: bool = False):
    """``(triangles, neighbours, the CDT triangulation)``: PythonCDT's (constrained, where
    ``edges`` are given) Delaunay triangulation of ``points``, its outside erased (with
    ``inside_rings``: all but what the edges enclose). Raises CDT's ``RuntimeError``."""
    import pythoncdt as cdt

    # AUTO reorders the points by a KD-tree of their positions: deterministic for the canonical
    # order the caller gives, and faster than inserting them as given (1.3 s against 2.2 s at 1M).
    crossing = cdt.IntersectingConstraintEdges.NOT_ALLOWED if edges is None else \
        cdt.IntersectingConstraintEdges.TRY_RESOLVE
    triangulation = cdt.Triangulation(cdt.VertexInsertionOrder.AUTO, crossing, 0.0)
    triangulation.insert_vertices(np.ascontiguousarray(points, dtype=np.float64))
    if edges is not None:
        triangulation.insert_edges(np.ascontiguousarray(edges, dtype=np.uint32))
    # A constrained triangulation's vertices are read back (with those CDT added), so CDT erases
    # its super triangle; a plain one's triangles are filtered in numpy.
    plain = edges is None and not inside_rings
    if inside_rings:
        triangulation.erase_outer_triangles_and_holes()
    elif not plain:
        triangulation.erase_super_triangle()
    triangles, neighbours = _triangle_table(triangulation.triangles_array(copy=False), without_super_triangle=plain)
    return triangles, neighbours, triangulation


def _triangle_table(table, without_super_triangle: bool) -> Tuple[np.ndarray, np.ndarray]:
    """``(triangles, neighbours)`` read from CDT's triangle ``table``. ``without_super_triangle``:
    only the triangles on none of the super-triangle's vertices 0-2, renumbered, as CDT's
    ``erase_super_triangle`` leaves them (the same triangles in the same order, tested): at a
    million nodes CDT's erase and the read take 0.84-0.88 s, this 0.17 s (the plain
    triangulation's vertices are never read back, so CDT's vertex table may keep its three)."""
    vertices = table["vertices"]  # counter-clockwise
    # Read as int32, CDT's NO_NEIGHBOR (the largest uint32) is -1 already; CDT's neighbour k lies
    # across edge (k, k+1), which is opposite corner k+2.
    across = table["neighbors"].view(np.int32)
    if not without_super_triangle:
        return vertices.astype(np.int64), across[:, [1, 2, 0]].astype(np.int64)
    kept = np.flatnonzero((vertices[:, 0] >= 3) & (vertices[:, 1] >= 3) & (vertices[:, 2] >= 3))
    index = np.full(vertices.shape[0] + 1, -1, dtype=np.int64)  # the last slot: NO_NEIGHBOR (-1) stays -1
    index[kept] = np.arange(kept.size)
    return vertices[kept].astype(np.int64) - 3, index[across[kept][:, [1, 2, 0]]]


def constrained_delaunay(points: np.ndarray, edges: np.ndarray, *, inside_rings: bool = False,
                         what: str = "the breaklines") -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(triangles (m, 3), neighbours (m, 3), points (n', 2))``: PythonCDT's constrained
    Delaunay triangulation of ``points (n, 2)`` (distinct, centred) in which every edge of
    ``edges (e, 2)`` (indices) is a chain of triangle edges (``inside_rings``: only the
    triangles the edges enclose, the edges being closed rings). Where constrained edges cross,
    or one runs through a point, CDT splits them: the points it adds follow the given ones.
    ``what`` the edges are, for the error message."""
    if not pythoncdt_version():
        raise ValueError(BREAKLINES_NEED_PYTHONCDT)
    try:
        triangles, neighbours, triangulation = _cdt(points, edges, inside_rings)
    except RuntimeError as error:
        raise ValueError(f"the constrained triangulation failed ({str(error).splitlines()[0]}); check "
                         f"{what} for vertices that (nearly) coincide") from None
    table = triangulation.vertices_array(copy=True)
    vertices = np.column_stack([table["x"], table["y"]]).astype(np.float64)
    return triangles, neighbours, vertices


def _qhull(points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    from scipy.spatial import Delaunay, QhullError

    from .topology import signed_areas

    try:
        result = Delaunay(points)
    except QhullError as error:
        raise ValueError(
            "the triangulation failed: the nodes are (nearly) all on one line or coincide "
            f"({str(error).splitlines()[0] if str(error) else 'Qhull error'}); check the coordinates"
        ) from None
    triangles = np.array(result.simplices, dtype=np.int64)
    neighbours = np.array(result.neighbors, dtype=np.int64)
    clockwise = signed_areas(points, triangles) < 0
    # Swap corners 1 and 2 of clockwise triangles, and the neighbours opposite them with them.
    triangles[clockwise, 1], triangles[clockwise, 2] = triangles[clockwise, 2], triangles[clockwise, 1].copy()
    neighbours[clockwise, 1], neighbours[clockwise, 2] = neighbours[clockwise, 2], neighbours[clockwise, 1].copy()
    return triangles, neighbours
