"""The AutoMesh Processing provider: its algorithms and the models shipped with the plugin."""

from __future__ import annotations

from pathlib import Path

from qgis.core import QgsProcessingModelAlgorithm, QgsProcessingProvider
from qgis.PyQt.QtGui import QIcon

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models"


def algorithm_classes():
    from ..algorithms.detectboundary import DetectBoundary
    from ..algorithms.exportadh import ExportAdh
    from ..algorithms.generatemesh import GenerateMesh
    from ..algorithms.importadh import ImportAdh
    from ..algorithms.meshwithinboundary import MeshWithinBoundary
    from ..algorithms.rastermesh import RasterMesh
    from ..algorithms.vesselroute import VesselRoute

    return [GenerateMesh, RasterMesh, DetectBoundary, MeshWithinBoundary, ExportAdh, ImportAdh, VesselRoute]


class AutoMeshProvider(QgsProcessingProvider):
    def id(self) -> str:
        return "automesh"

    def name(self) -> str:
        return "AutoMesh"

    def longName(self) -> str:  # noqa: N802 (QGIS's names)
        return "AutoMesh: finite-element meshes from scatter sets (CHETN-VI-47)"

    def icon(self) -> QIcon:
        return QIcon(str(ROOT / "icons" / "automesh.svg"))

    def svgIconPath(self) -> str:  # noqa: N802
        return str(ROOT / "icons" / "automesh.svg")

    def load(self) -> bool:
        from ..algorithms.adapter.cluster import add_settings

        add_settings(self)
        self.refreshAlgorithms()
        return True

    def unload(self) -> None:
        from ..algorithms.adapter.cluster import remove_settings

        remove_settings()

    def loadAlgorithms(self) -> None:  # noqa: N802
        for cls in algorithm_classes():
            self.addAlgorithm(cls())
        for path in sorted(MODELS.glob("*.model3")):
            model = QgsProcessingModelAlgorithm()
            if model.fromFile(str(path)):
                self.addAlgorithm(model)
