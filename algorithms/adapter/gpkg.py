"""GeoPackage files written in bulk: GDAL makes the file, its tables and its CRS, the rows go in
by multi-row SQLite inserts."""

from __future__ import annotations

import struct
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import numpy as np
from qgis.core import (
    QgsProcessingException,
)

from ...core.bulk import collector_paused
from .. import compat
from .feedback import check_cancelled

# A GeoPackage output gets GDAL's R-tree spatial index up to this many features; building it
# costs about 8 microseconds a feature (16 s for a 2M-element mesh), more than all the rest of
# the writing, and for big meshes the AdH mesh layer is the faster view anyway.
GPKG_INDEX_LIMIT = 250_000


GPKG_BATCH = 100_000


GPKG_ROWS_PER_STATEMENT = 64  # 64 rows of 9 values stay far below SQLite's 32,766 parameters


def gpkg_destination(parameters, name: str) -> Optional[str]:
    """The file path when output ``name`` is a new GeoPackage given as a plain ``.gpkg`` path
    (no layer name inside it, no appending), which :func:`write_gpkg` writes in bulk; else None
    and the output goes through QGIS's feature sink."""
    from qgis.core import QgsProcessingOutputLayerDefinition

    # The raw value, not parameterAsOutputLayer: that would also register a layer to load.
    value = parameters.get(name)
    if isinstance(value, QgsProcessingOutputLayerDefinition):
        if value.useRemapping() or value.sink.propertyType() != value.sink.StaticProperty:
            return None
        value = value.sink.staticValue()
    if not isinstance(value, str) or "|" in value or value.lower().startswith(("ogr:", "memory:")) \
            or not value.lower().endswith(".gpkg"):
        return None
    return value


def load_on_completion(alg, parameters, name: str, path: str, context) -> None:
    """Ask Processing to load the file written at ``path`` when the run ends, as it does for a
    sink, when the caller asked for it (the toolbox dialog's 'Open output file')."""
    from qgis.core import QgsProcessingContext, QgsProcessingOutputLayerDefinition, QgsProcessingUtils

    value = parameters.get(name)
    if not isinstance(value, QgsProcessingOutputLayerDefinition) or value.destinationProject is None:
        return
    label = value.destinationName or alg.parameterDefinition(name).description()
    hint = getattr(getattr(QgsProcessingUtils, "LayerHint", None), "Vector", None)
    details = QgsProcessingContext.LayerDetails(label, value.destinationProject, name, hint) if hint is not None \
        else QgsProcessingContext.LayerDetails(label, value.destinationProject, name)
    context.addLayerToLoadOnCompletion(path, details)


def write_gpkg(path: str, spec: Sequence[Tuple[str, object]], geometry_type: int, crs_text: Optional[str],
               count: int, rows, feedback, name: str) -> None:
    """A GeoPackage at ``path`` with one layer named after the file: fields ``spec`` (name, QGIS
    field type), OGR ``geometry_type`` and ``count`` features. ``rows(start, stop)`` gives those
    features as ``(wkb (k, w) uint8 ISO WKB, envelope (k, 4) min x, max x, min y, max y,
    attribute columns)``. GDAL makes the file, its tables and its CRS; the rows go in with bulk
    SQLite inserts (a QGIS sink converts each feature on its own, three times slower). Written
    to a temporary file in the same folder and renamed, so a failed run leaves no half file."""
    import os
    import sqlite3
    import tempfile

    from osgeo import gdal, ogr, osr

    target = Path(path)
    if not target.parent.is_dir():
        raise QgsProcessingException(f"cannot write {path}: the folder {target.parent} does not exist; "
                                     "create it or choose another path")
    table = target.stem
    handle, temporary = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=".gpkg", dir=target.parent)
    os.close(handle)
    os.unlink(temporary)
    kinds = ((compat.FIELD_LONG, ogr.OFTInteger64), (compat.FIELD_INT, ogr.OFTInteger),
             (compat.FIELD_DOUBLE, ogr.OFTReal), (compat.FIELD_STRING, ogr.OFTString))
    try:
        # GDAL's error mode is the process's (QGIS's): check results instead of switching it.
        dataset = ogr.GetDriverByName("GPKG").CreateDataSource(temporary, options=["ADD_GPKG_OGR_CONTENTS=NO"])
        srs = None
        if crs_text:
            srs = osr.SpatialReference()
            srs.SetFromUserInput(crs_text)
            srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
        layer = None if dataset is None else dataset.CreateLayer(
            table, srs, geometry_type, options=["SPATIAL_INDEX=NO", "GEOMETRY_NAME=geom", "FID=fid"])
        if layer is None:
            raise QgsProcessingException(f"cannot write {path}: {gdal.GetLastErrorMsg() or 'GDAL could not create it'}; "
                                         "choose a folder you can write to")
        for field_name, kind in spec:
            layer.CreateField(ogr.FieldDefn(field_name, next(v for k, v in kinds if k == kind)))
        layer = dataset = None  # closes the file
        database = sqlite3.connect(temporary)
        try:
            srs_id = database.execute("SELECT srs_id FROM gpkg_geometry_columns WHERE table_name = ?", (table,)).fetchone()[0]
            database.execute("PRAGMA synchronous = OFF")
            database.execute("PRAGMA journal_mode = MEMORY")
            with collector_paused():
                extent = _insert_rows(database, table, [field_name for field_name, _ in spec], srs_id, count, rows, feedback)
            if count:
                database.execute("UPDATE gpkg_contents SET min_x = ?, max_x = ?, min_y = ?, max_y = ? WHERE table_name = ?",
                                 (*(float(v) for v in extent), table))
            database.commit()
        finally:
            database.close()
        if count <= GPKG_INDEX_LIMIT:
            dataset = gdal.OpenEx(temporary, gdal.OF_VECTOR | gdal.OF_UPDATE)
            if dataset is not None:
                dataset.ReleaseResultSet(dataset.ExecuteSQL(f"SELECT CreateSpatialIndex('{table}', 'geom')"))
            dataset = None
        else:
            feedback.pushInfo(
                f"{target.name}: {count} {name} written without a spatial index (it would take about "
                f"{count * 8e-6:.0f} s); if you pan and zoom on it a lot, add one with Vector > Data "
                "Management Tools > Create Spatial Index")
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


def _insert_rows(database, table: str, names: Sequence[str], srs_id: int, count: int, rows, feedback) -> List[float]:
    """Insert ``count`` features from ``rows(start, stop)`` (see :func:`write_gpkg`) into ``table``
    as GeoPackage blobs and attribute columns ``names``; their extent (min x, max x, min y, max y)."""
    # GeoPackageBinary header: 'GP', version 0, flags 3 (little endian, xy envelope), srs_id.
    header = np.frombuffer(b"GP\x00\x03" + struct.pack("<i", srs_id), dtype=np.uint8)
    per_row = len(names) + 1
    columns_sql = ", ".join(f'"{name}"' for name in names)
    row_marks = "(?" + ", ?" * len(names) + ")"

    def insert(row_count: int) -> str:
        return f'INSERT INTO "{table}" (geom, {columns_sql}) VALUES ' + ", ".join([row_marks] * row_count)

    # Several rows per statement: a third of the time of one row each.
    many, step = insert(GPKG_ROWS_PER_STATEMENT), GPKG_ROWS_PER_STATEMENT * per_row
    extent = [np.inf, -np.inf, np.inf, -np.inf]
    for start in range(0, count, GPKG_BATCH):
        check_cancelled(feedback)
        stop = min(start + GPKG_BATCH, count)
        wkb, envelope, columns = rows(start, stop)
        blob = np.hstack([np.broadcast_to(header, (stop - start, 8)),
                          np.ascontiguousarray(envelope, dtype="<f8").view(np.uint8).reshape(-1, 32), wkb])
        width, view = blob.shape[1], memoryview(blob.reshape(-1))
        values = [None] * ((stop - start) * per_row)  # row after row: blob, then the attributes
        values[0::per_row] = [view[k * width:(k + 1) * width] for k in range(stop - start)]
        for j, column in enumerate(columns, start=1):
            values[j::per_row] = column
        whole = len(values) // step * step
        database.executemany(many, (values[i:i + step] for i in range(0, whole, step)))
        if whole < len(values):
            database.execute(insert((len(values) - whole) // per_row), values[whole:])
        extent = [min(extent[0], envelope[:, 0].min()), max(extent[1], envelope[:, 1].max()),
                  min(extent[2], envelope[:, 2].min()), max(extent[3], envelope[:, 3].max())]
        feedback.setProgress(100.0 * stop / max(count, 1))
    return extent
