"""Enum and type names that moved between QGIS 3.22 and QGIS 4: the new spelling where this QGIS
has it, else the 3.22 one (which newer releases deprecate and QGIS 4 removes)."""

from qgis.core import (
    Qgis,
    QgsProcessing,
    QgsProcessingParameterField,
    QgsProcessingParameterFile,
    QgsProcessingParameterNumber,
    QgsWkbTypes,
)
from qgis.PyQt.QtCore import QMetaType, QVariant

if hasattr(Qgis, "ProcessingSourceType"):  # QGIS >= 3.36
    SOURCE_POINT = Qgis.ProcessingSourceType.VectorPoint
    SOURCE_POLYGON = Qgis.ProcessingSourceType.VectorPolygon
    SOURCE_LINE = Qgis.ProcessingSourceType.VectorLine
    NUMBER_INTEGER = Qgis.ProcessingNumberParameterType.Integer
    NUMBER_DOUBLE = Qgis.ProcessingNumberParameterType.Double
    FIELD_NUMERIC = Qgis.ProcessingFieldParameterDataType.Numeric
    FILE_BEHAVIOUR_FILE = Qgis.ProcessingFileParameterBehavior.File
else:
    SOURCE_POINT = QgsProcessing.TypeVectorPoint
    SOURCE_POLYGON = QgsProcessing.TypeVectorPolygon
    SOURCE_LINE = QgsProcessing.TypeVectorLine
    NUMBER_INTEGER = QgsProcessingParameterNumber.Integer
    NUMBER_DOUBLE = QgsProcessingParameterNumber.Double
    FIELD_NUMERIC = QgsProcessingParameterField.Numeric
    FILE_BEHAVIOUR_FILE = QgsProcessingParameterFile.File

if hasattr(Qgis, "WkbType"):  # QGIS >= 3.30
    WKB_POINT_Z = Qgis.WkbType.PointZ
    WKB_POLYGON_Z = Qgis.WkbType.PolygonZ
    WKB_LINESTRING = Qgis.WkbType.LineString
else:
    WKB_POINT_Z = QgsWkbTypes.PointZ
    WKB_POLYGON_Z = QgsWkbTypes.PolygonZ
    WKB_LINESTRING = QgsWkbTypes.LineString

if hasattr(Qgis, "ProcessingParameterFlag"):  # QGIS >= 3.36
    PARAMETER_ADVANCED = Qgis.ProcessingParameterFlag.Advanced
    PARAMETER_OPTIONAL = Qgis.ProcessingParameterFlag.Optional
else:
    from qgis.core import QgsProcessingParameterDefinition

    PARAMETER_ADVANCED = QgsProcessingParameterDefinition.FlagAdvanced
    PARAMETER_OPTIONAL = QgsProcessingParameterDefinition.FlagOptional

if hasattr(Qgis, "DistanceUnit"):  # QGIS >= 3.30
    METRES = Qgis.DistanceUnit.Meters
else:
    from qgis.core import QgsUnitTypes

    METRES = QgsUnitTypes.DistanceMeters

from qgis.core import QgsFeatureSink  # noqa: E402

FAST_INSERT = getattr(QgsFeatureSink, "FastInsert", None) or QgsFeatureSink.Flag.FastInsert

if hasattr(Qgis, "CrsWktVariant"):  # QGIS >= 3.36
    WKT2 = Qgis.CrsWktVariant.Wkt2_2019
else:
    from qgis.core import QgsCoordinateReferenceSystem

    WKT2 = QgsCoordinateReferenceSystem.WKT2_2019

if Qgis.QGIS_VERSION_INT >= 33800:  # QgsField takes QMetaType from 3.38; QVariant types go in Qt 6
    _types = getattr(QMetaType, "Type", QMetaType)
    FIELD_INT = _types.Int
    FIELD_LONG = _types.LongLong
    FIELD_DOUBLE = _types.Double
    FIELD_STRING = _types.QString
else:
    FIELD_INT = QVariant.Int
    FIELD_LONG = QVariant.LongLong
    FIELD_DOUBLE = QVariant.Double
    FIELD_STRING = QVariant.String


def has_z(wkb_type) -> bool:
    """True if a layer's geometry type carries Z."""
    return QgsWkbTypes.hasZ(wkb_type)


def _geometry_type_is(wkb_type, name: str, old_name: str) -> bool:
    kind = QgsWkbTypes.geometryType(wkb_type)
    new_enum = getattr(Qgis, "GeometryType", None)
    return kind == getattr(new_enum, name, None) or kind == getattr(QgsWkbTypes, old_name, -1)


def is_point_type(wkb_type) -> bool:
    return _geometry_type_is(wkb_type, "Point", "PointGeometry")


def is_line_type(wkb_type) -> bool:
    return _geometry_type_is(wkb_type, "Line", "LineGeometry")
