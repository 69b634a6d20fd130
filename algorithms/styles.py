"""Styles for the layers the algorithms load: outline, wireframe, red dropped nodes, coloured bed."""

from __future__ import annotations

from qgis.core import (
    QgsFillSymbol,
    QgsMarkerSymbol,
    QgsProcessingLayerPostProcessorInterface,
    QgsSingleSymbolRenderer,
)

_KEEP_ALIVE = []


def style_boundary_layer(layer) -> None:
    symbol = QgsFillSymbol.createSimple({"color": "0,0,0,0", "outline_color": "31,120,180,255",
                                         "outline_width": "0.6", "style": "no"})
    layer.setRenderer(QgsSingleSymbolRenderer(symbol))
    layer.triggerRepaint()


def style_mesh_triangles(layer) -> None:
    symbol = QgsFillSymbol.createSimple({"color": "0,0,0,0", "outline_color": "90,90,90,255",
                                         "outline_width": "0.1", "style": "no"})
    layer.setRenderer(QgsSingleSymbolRenderer(symbol))
    layer.triggerRepaint()


def style_dropped_layer(layer) -> None:
    symbol = QgsMarkerSymbol.createSimple({"name": "circle", "color": "227,26,28,255",
                                           "outline_color": "255,255,255,255", "size": "2.4"})
    layer.setRenderer(QgsSingleSymbolRenderer(symbol))
    layer.triggerRepaint()


def style_mesh_layer(layer) -> None:
    """Colour the mesh layer by its first dataset (the bed elevation) and show the edges."""
    settings = layer.rendererSettings()
    try:
        group = layer.datasetGroupsIndexes()[0] if layer.datasetGroupsIndexes() else 0
        settings.setActiveScalarDatasetGroup(group)
        frame = settings.nativeMeshSettings()
        frame.setEnabled(True)
        settings.setNativeMeshSettings(frame)
    except (AttributeError, IndexError):
        pass
    layer.setRendererSettings(settings)
    layer.triggerRepaint()


class StylePostProcessor(QgsProcessingLayerPostProcessorInterface):
    def __init__(self, style) -> None:
        super().__init__()
        self.style = style

    def postProcessLayer(self, layer, context, feedback):  # noqa: N802 (QGIS's name)
        if layer is not None and layer.isValid():
            self.style(layer)


def style_on_load(context, destination_id: str, style) -> None:
    """Apply ``style`` to output ``destination_id`` when Processing loads it (also in models)."""
    if not destination_id or not context.willLoadLayerOnCompletion(destination_id):
        return
    processor = StylePostProcessor(style)
    _KEEP_ALIVE.append(processor)
    context.layerToLoadOnCompletionDetails(destination_id).setPostProcessor(processor)
