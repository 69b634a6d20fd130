"""Enum and type names that moved between QGIS 3.22 and QGIS 4: the new spelling where this QGIS
has it, else the 3.22 one (which newer releases deprecate and QGIS 4 removes)."""

import qgis.core
from qgis.core import Qgis, QgsFeatureSink, QgsWkbTypes
from qgis.PyQt.QtCore import QMetaType, QVariant


def _members(enum: str, names: tuple, owner: str, old_names: tuple) -> tuple:
    """``names`` of the enum ``Qgis.<enum>`` where this QGIS has it, else ``old_names`` of the
    class ``owner`` of qgis.core (QGIS 3.22's spelling, which newer releases deprecate and QGIS 4
    removes; looked up only where it is needed)."""
    new = getattr(Qgis, enum, None)
    if new is not None:
        return tuple(getattr(new, name) for name in names)
    old = getattr(qgis.core, owner)
    return tuple(getattr(old, name) for name in old_names)


# The new spellings came with QGIS 3.36, WkbType and DistanceUnit with 3.30.
SOURCE_POINT, SOURCE_POLYGON, SOURCE_LINE = _members(
    "ProcessingSourceType", ("VectorPoint", "VectorPolygon", "VectorLine"),
    "QgsProcessing", ("TypeVectorPoint", "TypeVectorPolygon", "TypeVectorLine"))
NUMBER_INTEGER, NUMBER_DOUBLE = _members("ProcessingNumberParameterType", ("Integer", "Double"),
                                         "QgsProcessingParameterNumber", ("Integer", "Double"))
(FIELD_NUMERIC,) = _members("ProcessingFieldParameterDataType", ("Numeric",), "QgsProcessingParameterField",
                            ("Numeric",))
(FILE_BEHAVIOUR_FILE,) = _members("ProcessingFileParameterBehavior", ("File",), "QgsProcessingParameterFile", ("File",))
WKB_POINT_Z, WKB_POLYGON_Z, WKB_LINESTRING = _members(
    "WkbType", ("PointZ", "PolygonZ", "LineString"), "QgsWkbTypes", ("PointZ", "PolygonZ", "LineString"))
PARAMETER_ADVANCED, PARAMETER_OPTIONAL = _members("ProcessingParameterFlag", ("Advanced", "Optional"),
                                                  "QgsProcessingParameterDefinition", ("FlagAdvanced", "FlagOptional"))
(METRES,) = _members("DistanceUnit", ("Meters",), "QgsUnitTypes", ("DistanceMeters",))
(WKT2,) = _members("CrsWktVariant", ("Wkt2_2019",), "QgsCoordinateReferenceSystem", ("WKT2_2019",))
FAST_INSERT = getattr(QgsFeatureSink, "FastInsert", None) or QgsFeatureSink.Flag.FastInsert

# QgsField takes QMetaType from 3.38; QVariant types go in Qt 6.
_FIELD_TYPES = getattr(QMetaType, "Type", QMetaType) if Qgis.QGIS_VERSION_INT >= 33800 else QVariant
FIELD_INT, FIELD_LONG, FIELD_DOUBLE = _FIELD_TYPES.Int, _FIELD_TYPES.LongLong, _FIELD_TYPES.Double
FIELD_STRING = _FIELD_TYPES.QString if _FIELD_TYPES is not QVariant else QVariant.String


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
