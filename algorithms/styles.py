"""Styles for the layers the algorithms load: outline, wireframe, red dropped nodes, coloured bed."""

from __future__ import annotations

from qgis.core import (
    QgsFillSymbol,
    QgsMarkerSymbol,
    QgsProcessingLayerPostProcessorInterface,
    QgsSingleSymbolRenderer,
)

# Post-processors must outlive processAlgorithm(); QGIS holds only a pointer to them.
_KEEP_ALIVE = []


def kept_alive(processor):
    _KEEP_ALIVE.append(processor)
    return processor


def _render(layer, renderer) -> None:
    layer.setRenderer(renderer)
    layer.triggerRepaint()


def style_boundary_layer(layer) -> None:
    outline = QgsFillSymbol.createSimple({"color": "0,0,0,0", "outline_color": "31,120,180,255",
                                          "outline_width": "0.6", "style": "no"})
    _render(layer, QgsSingleSymbolRenderer(outline))


def style_mesh_triangles(layer) -> None:
    """A thin wireframe; elements with a smallest angle under 20 degrees shaded orange, under 10
    red, so that a modeller sees at once where the mesh is poor."""
    from qgis.core import QgsRuleBasedRenderer

    def fill(colour: str, outline: str = "90,90,90,255"):
        return QgsFillSymbol.createSimple({"color": colour, "outline_color": outline, "outline_width": "0.1",
                                           "style": "solid" if colour != "0,0,0,0" else "no"})

    root = QgsRuleBasedRenderer.Rule(None)
    for label, expression, colour in (
        ("smallest angle under 10 degrees", '"min_angle" < 10', "227,26,28,200"),
        ("smallest angle 10 to 20 degrees", '"min_angle" >= 10 AND "min_angle" < 20', "253,174,97,200"),
        ("element", "ELSE", "0,0,0,0"),
    ):
        root.appendChild(QgsRuleBasedRenderer.Rule(fill(colour), 0, 0, expression, label))
    _render(layer, QgsRuleBasedRenderer(root))


def style_dropped_layer(layer) -> None:
    red = QgsMarkerSymbol.createSimple({"name": "circle", "color": "227,26,28,255",
                                        "outline_color": "255,255,255,255", "size": "2.4"})
    _render(layer, QgsSingleSymbolRenderer(red))


def style_route_layer(layer) -> None:
    """A bold dark-blue line through every vertex of the route, with arrowheads along it and at
    its end. (QGIS's arrow symbol layer, when not curved, draws first vertex to last only.)"""
    from qgis.core import QgsLineSymbol, QgsMarkerLineSymbolLayer

    symbol = QgsLineSymbol.createSimple({"line_color": "8,48,107,255", "line_width": "0.9", "capstyle": "round"})
    for placement in ("interval", "lastvertex"):
        heads = QgsMarkerLineSymbolLayer.create({"placement": placement, "interval": "25", "rotate": "1"})
        heads.setSubSymbol(QgsMarkerSymbol.createSimple({"name": "filled_arrowhead", "color": "8,48,107,255",
                                                         "outline_style": "no", "size": "4" if placement == "lastvertex"
                                                         else "2.6"}))
        symbol.appendSymbolLayer(heads)
    _render(layer, QgsSingleSymbolRenderer(symbol))


def style_mesh_layer(layer) -> None:
    """Colour the mesh layer by its first dataset (the bed elevation of an AdH file) from blue
    (deep) to green (high), and draw the element edges."""
    from qgis.core import QgsColorRampShader, QgsMeshDatasetIndex, QgsStyle

    settings = layer.rendererSettings()
    groups = layer.datasetGroupsIndexes() if hasattr(layer, "datasetGroupsIndexes") else [0]
    if groups:
        group = groups[0]
        metadata = layer.datasetGroupMetadata(QgsMeshDatasetIndex(group))
        scalar = settings.scalarSettings(group)
        low, high = metadata.minimum(), metadata.maximum()
        if high <= low:
            high = low + 1.0
        scalar.setClassificationMinimumMaximum(low, high)
        ramp = QgsStyle.defaultStyle().colorRamp("Spectral") or QgsStyle.defaultStyle().colorRamp("Blues")
        shader = QgsColorRampShader(low, high, ramp)
        shader.classifyColorRamp(5)
        scalar.setColorRampShader(shader)
        settings.setScalarSettings(group, scalar)
        settings.setActiveScalarDatasetGroup(group)
    frame = settings.nativeMeshSettings()
    frame.setEnabled(True)
    settings.setNativeMeshSettings(frame)
    layer.setRendererSettings(settings)
    layer.triggerRepaint()


class StylePostProcessor(QgsProcessingLayerPostProcessorInterface):
    """Calls ``style(layer)`` on a layer Processing loaded."""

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
    context.layerToLoadOnCompletionDetails(destination_id).setPostProcessor(kept_alive(StylePostProcessor(style)))
