"""Readers for the real meshes and soundings in ../shared/data/real (used by tests and benchmarks).

The folder is never copied into the repository; set AUTOMESH_REAL_DATA to read it elsewhere.
Each reader returns plain arrays: nodes ``(n, 3)`` in the file's units, triangles ``(m, 3)``
0-based where the file has elements.
"""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path
from typing import Optional, Tuple

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
REAL_DATA = Path(os.environ.get("AUTOMESH_REAL_DATA", ROOT.parent / "shared" / "data" / "real"))


def real_file(*parts: str) -> Optional[Path]:
    """The path of a real data file, or None when the shared folder or file is absent."""
    path = REAL_DATA.joinpath(*parts)
    return path if path.exists() else None


def missing_reason(*parts: str) -> str:
    return f"real data {'/'.join(parts)} not found under {REAL_DATA} (set AUTOMESH_REAL_DATA)"


def read_fort14(path: Path) -> Tuple[np.ndarray, np.ndarray]:
    """ADCIRC fort.14: ``(nodes (n, 3) lon/lat/depth, triangles (m, 3) 0-based)``."""
    with open(path, encoding="ascii", errors="replace") as handle:
        handle.readline()
        ne, nn = (int(v) for v in handle.readline().split()[:2])
        node_rows = np.loadtxt(io.StringIO("".join(handle.readline() for _ in range(nn))))
        elem_rows = np.loadtxt(io.StringIO("".join(handle.readline() for _ in range(ne))), dtype=np.int64)
    ids = node_rows[:, 0].astype(np.int64)
    index = np.empty(ids.max() + 1, dtype=np.int64)
    index[ids] = np.arange(ids.size)
    return node_rows[:, 1:4], index[elem_rows[:, 2:5]]


def read_2dm(path: Path) -> Tuple[np.ndarray, np.ndarray]:
    """SMS 2DM: ``(nodes (n, 3), triangles (m, 3) 0-based)``; quads split in two triangles."""
    nodes, tris = {}, []
    with open(path, encoding="ascii", errors="replace") as handle:
        for line in handle:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "ND":
                nodes[int(parts[1])] = (float(parts[2]), float(parts[3]), float(parts[4]))
            elif parts[0] == "E3T":
                tris.append([int(v) for v in parts[2:5]])
            elif parts[0] == "E4Q":
                a, b, c, d = (int(v) for v in parts[2:6])
                tris += [[a, b, c], [a, c, d]]
    ids = np.array(sorted(nodes))
    index = np.empty(ids.max() + 1, dtype=np.int64)
    index[ids] = np.arange(ids.size)
    return np.array([nodes[i] for i in ids]), index[np.array(tris)]


COOS_GRID_CRS, COOS_SURVEY_CRS = "EPSG:32127", "EPSG:32610"
COOS_GRID, COOS_SURVEY = "Coos Bay model-grid bathymetry", "Coos Bay 2018 single-beam survey"
COOS_CRS = {COOS_GRID: COOS_GRID_CRS, COOS_SURVEY: COOS_SURVEY_CRS}  # of each set of coos_bay_sets


def read_coos_bay_grid(path: Path) -> np.ndarray:
    """Coos Bay model-grid bathymetry: ``(n, 3)`` x, y (COOS_GRID_CRS metres), depth positive down."""
    return np.loadtxt(path)


def read_coos_bay_singlebeam(path: Path) -> np.ndarray:
    """Coos Bay 2018 single-beam survey: ``(n, 3)`` lon, lat, depth (positive down: -elevation)."""
    rows = []
    with zipfile.ZipFile(path) as archive:
        for name in sorted(archive.namelist()):
            if not name.endswith(".txt"):
                continue
            data = np.loadtxt(io.BytesIO(archive.read(name)), usecols=(1, 2, 3), ndmin=2)
            rows.append(data)
    data = np.vstack(rows)
    return np.column_stack([data[:, 1], data[:, 0], -data[:, 2]])


CASES = {
    "shinnecock": ("shinnecock_inlet", "fort.14"),
    "apes": ("apes_pamlico", "fort.14"),
    "mississippi": ("mississippi_river_nola", "ms-riv_quad.2dm"),
}
UTM_OF = {"shinnecock": "EPSG:32618", "apes": "EPSG:32618", "mississippi": "EPSG:32615"}


def read_case(name: str) -> Optional[Tuple[np.ndarray, np.ndarray]]:
    """The human mesh of a real case, ``(nodes lon/lat/depth, triangles)``, or None if absent."""
    path = real_file(*CASES[name])
    if path is None:
        return None
    return read_2dm(path) if path.suffix == ".2dm" else read_fort14(path)


def project(lonlat: np.ndarray, crs: str) -> np.ndarray:
    """``(n, 2)`` lon/lat to ``crs`` with pyproj (always_xy)."""
    from pyproj import Transformer

    transformer = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    x, y = transformer.transform(lonlat[:, 0], lonlat[:, 1])
    return np.column_stack([x, y])


LABELS = {"shinnecock": "Shinnecock Inlet", "mississippi": "Mississippi at New Orleans",
          "apes": "Albemarle-Pamlico Sounds"}


def projected_case(name: str) -> Optional[Tuple[np.ndarray, np.ndarray]]:
    """``(nodes (n, 3) in UTM metres with depth, triangles (m, 3))`` of a real human mesh, or None
    if absent."""
    case = read_case(name)
    if case is None:
        return None
    nodes, triangles = case
    return np.column_stack([project(nodes[:, :2], UTM_OF[name]), nodes[:, 2]]), triangles


def human_meshes():
    """``(label, nodes (n, 3) in UTM metres with depth, triangles (m, 3))`` of each real human
    mesh present; prints why one is skipped."""
    for name, label in LABELS.items():
        case = projected_case(name)
        if case is None:
            print(f"\n({label}: skipped, {missing_reason(*CASES[name])})")
            continue
        yield (label, *case)


def coos_bay_sets():
    """``(label, xyz (n, 3) in metres with depth)``: the Coos Bay grid and survey, where present."""
    grid = real_file("coos_bay", "CoosBay_Bathy_ModelGrid_Conroy.dat")
    if grid is not None:
        yield COOS_GRID, read_coos_bay_grid(grid)
    survey = real_file("coos_bay", "SingleBeam_2018Survey_text_files.zip")
    if survey is not None:
        data = read_coos_bay_singlebeam(survey)
        yield COOS_SURVEY, np.column_stack([project(data[:, :2], COOS_SURVEY_CRS), data[:, 2]])


BEYOND_GRID = 1.5  # grid spacings from the nearest model-grid node beyond which a point is land
# (seven points per element: the centroid and six between it and the corners)
JUDGE_POINTS = np.array([[1 / 3, 1 / 3, 1 / 3], [0.6, 0.2, 0.2], [0.2, 0.6, 0.2], [0.2, 0.2, 0.6],
                         [0.45, 0.45, 0.1], [0.1, 0.45, 0.45], [0.45, 0.1, 0.45]])


def coos_bay_land_judge(crs: str):
    """``area_over_land(xy (n, 2) in crs, triangles (m, 3)) -> m²``, or None without the grid.
    Coos Bay has no true outline, but its model grid covers the water of the estuary (and the
    shelf): an element's part further than BEYOND_GRID times the local grid spacing (the median
    distance of the nearest grid node to its 6 nearest) from every grid node is over land."""
    from pyproj import Transformer
    from scipy.spatial import cKDTree

    from automesh.core.topology import signed_areas

    path = real_file("coos_bay", "CoosBay_Bathy_ModelGrid_Conroy.dat")
    if path is None:
        return None
    grid = read_coos_bay_grid(path)
    x, y = Transformer.from_crs(COOS_GRID_CRS, crs, always_xy=True).transform(grid[:, 0], grid[:, 1])
    tree = cKDTree(np.column_stack([x, y]))
    distance, _ = tree.query(tree.data, k=7)
    spacing = np.median(distance[:, 1:], axis=1)

    def area_over_land(xy: np.ndarray, triangles: np.ndarray) -> float:
        points = np.einsum("sk,tkd->tsd", JUDGE_POINTS, xy[triangles])
        far, nearest = tree.query(points.reshape(-1, 2))
        land = (far > BEYOND_GRID * spacing[nearest]).reshape(points.shape[:2]).mean(axis=1)
        return float(np.sum(land * np.abs(signed_areas(xy, triangles))))

    return area_over_land


LAND_DEPTH = -5.0  # the depth given to cells outside a mesh when it is rasterised: 5 m above the shoreline


def rasterised(xyz: np.ndarray, triangles: np.ndarray, columns: int):
    """A bathymetry raster made from a real mesh: ``(values (rows, columns) depth positive down,
    (x0, y0, cell))``, the bed linear on the mesh's triangles at each cell centre (matplotlib's
    triangle finder) and LAND_DEPTH outside the mesh (square cells, ``columns`` across its extent)."""
    from matplotlib.tri import LinearTriInterpolator, Triangulation

    west, south = xyz[:, :2].min(axis=0)
    east, north = xyz[:, :2].max(axis=0)
    cell = (east - west) / columns
    rows = int(np.ceil((north - south) / cell))
    x0, y0 = west, south + rows * cell
    local = xyz[:, :2] - [west, south]
    interpolate = LinearTriInterpolator(Triangulation(local[:, 0], local[:, 1], triangles), xyz[:, 2])
    cx = (np.arange(columns) + 0.5) * cell
    values = np.empty((rows, columns))
    for r in range(rows):  # a row at a time: millions of cells in little memory
        row = interpolate(cx, np.full(columns, (rows - r - 0.5) * cell))
        values[r] = np.ma.filled(row, LAND_DEPTH)
    return values, (float(x0), float(y0), float(cell))


def tin_water(xyz: np.ndarray, triangles: np.ndarray):
    """The water of a mesh, ``xyz (n, 3)`` with depth positive down: where its bed, linear on each
    triangle, is below 0, exactly (each triangle cut where the depth crosses 0 along its edges,
    the crossing on a shared edge computed once from its lower node); a shapely (Multi)Polygon."""
    import shapely

    depth = xyz[:, 2]
    wet = depth[triangles] > 0
    count = wet.sum(axis=1)

    def crossing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        low, high = np.minimum(a, b), np.maximum(a, b)
        t = depth[low] / (depth[low] - depth[high])
        return xyz[low, :2] + t[:, None] * (xyz[high, :2] - xyz[low, :2])

    pieces = [shapely.polygons(xyz[triangles[count == 3], :2])]
    for wet_count in (1, 2):
        rows = triangles[count == wet_count]
        flags = wet[count == wet_count]
        # Rotate each triangle so that its odd corner (the one wet, or the one dry) comes first.
        odd = np.argmax(flags if wet_count == 1 else ~flags, axis=1)
        order = (odd[:, None] + np.arange(3)) % 3
        first, second, third = (np.take_along_axis(rows, order[:, k:k + 1], axis=1)[:, 0] for k in range(3))
        a, b = crossing(first, second), crossing(first, third)
        if wet_count == 1:
            rings = np.stack([xyz[first, :2], a, b], axis=1)
        else:
            rings = np.stack([a, xyz[second, :2], xyz[third, :2], b], axis=1)
        pieces.append(shapely.polygons(rings))
    return shapely.coverage_union_all(np.concatenate(pieces))


def gdal_level_water(elevation: np.ndarray, x0: float, y0: float, cell: float, level: float = 0.0):
    """GDAL's own polygon of the water below ``level`` in a north-up raster of square cells
    (``gdal.ContourGenerateEx`` with POLYGONIZE, pixel centres the surface's nodes): the polygon
    that holds the lowest cell's centre."""
    import shapely
    from osgeo import gdal, ogr

    rows, cols = elevation.shape
    raster = gdal.GetDriverByName("MEM").Create("", cols, rows, 1, gdal.GDT_Float64)
    raster.SetGeoTransform((x0, cell, 0.0, y0, 0.0, -cell))
    raster.GetRasterBand(1).WriteArray(elevation)
    source = ogr.GetDriverByName("Memory").CreateDataSource("")  # kept: its layer dies with it
    layer = source.CreateLayer("contour", geom_type=ogr.wkbMultiPolygon)
    gdal.ContourGenerateEx(raster.GetRasterBand(1), layer, options=[f"FIXED_LEVELS={level}", "POLYGONIZE=YES"])
    polygons = [shapely.from_wkb(bytes(feature.GetGeometryRef().ExportToWkb())) for feature in layer]
    lowest = np.unravel_index(np.nanargmin(elevation), elevation.shape)
    point = shapely.Point(x0 + (lowest[1] + 0.5) * cell, y0 - (lowest[0] + 0.5) * cell)
    return next(p for p in polygons if p.covers(point))
