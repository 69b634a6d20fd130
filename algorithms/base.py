"""The small base class every AutoMesh algorithm stands on."""

from __future__ import annotations

from pathlib import Path

from qgis.core import QgsProcessingAlgorithm, QgsProcessingException
from qgis.PyQt.QtCore import QCoreApplication
from qgis.PyQt.QtGui import QIcon

from ..core.progress import Cancelled
from . import compat

PAPER = (
    "Loney, D. A., Yeates, E. M., and Hargis, B. H. 2018. Automatic Mesh Generation and "
    "Filtering: The AutoMesh Tool. ERDC/CHL CHETN-VI-47. Vicksburg, MS: U.S. Army Engineer "
    "Research and Development Center."
)
PAPER_URL = "https://dx.doi.org/10.21079/11681/26530"
ICON = Path(__file__).resolve().parent.parent / "icons" / "automesh.svg"
# The one message of a cancelled run, wherever it stopped.
CANCELLED = "the run was cancelled; no AdH file was written and any layer it started is incomplete"

def dependency_problem():
    """Why the core cannot run in this QGIS, or None: shapely must be 2.x and use QGIS's GEOS.

    A shapely wheel from PyPI carries its own GEOS; inside QGIS the two GEOS libraries' symbols
    mix and shapely's predicates crash the whole application.
    """
    try:
        import shapely
    except ImportError:
        return "AutoMesh needs the Python package shapely (2.0 or newer); install it for QGIS's Python"
    if int(shapely.__version__.split(".")[0]) < 2:
        return (f"AutoMesh needs shapely 2.0 or newer; this QGIS has shapely {shapely.__version__}. "
                "Install shapely 2 built on QGIS's GEOS: pip install --no-binary shapely 'shapely>=2,<2.2' "
                "(needs libgeos-dev), or your distribution's python3-shapely 2")
    from qgis.core import Qgis

    qgis_geos = tuple(int(v) for v in Qgis.geosVersion().split("-")[0].split(".")[:3])
    if tuple(shapely.geos_version) != qgis_geos:
        return (f"shapely {shapely.__version__} uses GEOS {'.'.join(map(str, shapely.geos_version))} but QGIS uses "
                f"GEOS {'.'.join(map(str, qgis_geos))}; in one program they crash. Install a shapely built on "
                "QGIS's GEOS: pip install --force-reinstall --no-binary shapely 'shapely>=2,<2.2' (needs libgeos-dev)")
    return None


class AutoMeshAlgorithm(QgsProcessingAlgorithm):
    """Holds name, group, help and icon; subclasses define ``NAME``, ``DISPLAY_NAME``, ``HELP``
    and ``run_algorithm()`` (not ``run``, which QgsProcessingAlgorithm has). Core errors
    (``ValueError``) and cancellation (the core's ``Cancelled``, which the adapter raises too)
    become ``QgsProcessingException`` with the core's message."""

    NAME = ""
    DISPLAY_NAME = ""
    HELP = ""
    GROUP = "Mesh generation"
    GROUP_ID = "meshgeneration"

    def tr(self, text: str) -> str:
        return QCoreApplication.translate("AutoMesh", text)

    def name(self) -> str:
        return self.NAME

    def displayName(self) -> str:  # noqa: N802 (QGIS's names)
        return self.tr(self.DISPLAY_NAME)

    def group(self) -> str:
        return self.tr(self.GROUP)

    def groupId(self) -> str:  # noqa: N802
        return self.GROUP_ID

    def shortDescription(self) -> str:  # noqa: N802
        """The first sentence of the help, for tooltips and ``qgis_process list``."""
        import re

        text = re.sub(r"<[^>]+>", "", self.HELP).strip()
        return self.tr(text.split(". ")[0].rstrip(".") + ".")

    def shortHelpString(self) -> str:  # noqa: N802
        return self.tr(self.HELP) + f"<p><b>Reference</b>: {PAPER} <a href='{PAPER_URL}'>{PAPER_URL}</a></p>"

    def helpUrl(self) -> str:  # noqa: N802
        return PAPER_URL

    def icon(self) -> QIcon:
        return QIcon(str(ICON))

    def createInstance(self):  # noqa: N802
        return type(self)()

    def canExecute(self):  # noqa: N802
        problem = dependency_problem()
        return problem is None, problem or ""

    def processAlgorithm(self, parameters, context, feedback):  # noqa: N802
        problem = dependency_problem()
        if problem:
            raise QgsProcessingException(problem)
        try:
            return self.run_algorithm(parameters, context, feedback)
        except ValueError as error:
            raise QgsProcessingException(str(error)) from None
        except Cancelled:
            raise QgsProcessingException(CANCELLED) from None

    def run_algorithm(self, parameters, context, feedback) -> dict:
        raise NotImplementedError

    # --- helpers shared by the algorithms ---------------------------------------------------

    def sink(self, parameters, key: str, context, fields, wkb_type, crs):
        """``(sink, destination id)`` for output ``key``; ``(None, None)`` for an optional output
        the caller left out; a clear error when a requested one cannot be made."""
        sink, dest = self.parameterAsSink(parameters, key, context, fields, wkb_type, crs)
        if sink is None:
            definition = self.parameterDefinition(key)
            if definition is not None and definition.flags() & compat.PARAMETER_OPTIONAL and not parameters.get(key):
                return None, None
            raise QgsProcessingException(self.invalidSinkError(parameters, key))
        return sink, dest
