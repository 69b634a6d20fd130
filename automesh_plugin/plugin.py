"""The plugin class QGIS creates through ``classFactory``."""

from __future__ import annotations

from qgis.core import QgsApplication

from .provider import AutoMeshProvider


class AutoMeshPlugin:
    """Registers the AutoMesh Processing provider; it has no other user interface."""

    def __init__(self, iface) -> None:
        self.iface = iface
        self.provider = None

    def initProcessing(self) -> None:  # noqa: N802 (QGIS's names)
        """Called by QGIS, also headless (qgis_process), when the plugin is loaded."""
        if self.provider is None:
            self.provider = AutoMeshProvider()
            QgsApplication.processingRegistry().addProvider(self.provider)

    def initGui(self) -> None:  # noqa: N802
        self.initProcessing()

    def unload(self) -> None:
        if self.provider is not None:
            QgsApplication.processingRegistry().removeProvider(self.provider)
            self.provider = None
