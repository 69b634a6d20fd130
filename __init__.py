"""AutoMesh for QGIS: automatic finite-element meshes from depth-node scatter sets (CHETN-VI-47).

QGIS calls :func:`classFactory`; nothing QGIS is imported at module level, so ``automesh.core``
imports (and is tested) without QGIS.
"""


def classFactory(iface):  # noqa: N802 (QGIS's name)
    """Entry point QGIS calls to create the plugin."""
    from .automesh_plugin.plugin import AutoMeshPlugin

    return AutoMeshPlugin(iface)
