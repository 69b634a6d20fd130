"""A scripted QGIS desktop session: the generatemesh dialog run on the sample, with screenshots.

QGIS runs this with ``--code``; AUTOMESH_SESSION_OUT names the folder for ``dialog.png``,
``map.png``, ``adh.2dm`` and ``session.json`` (what was loaded, with which CRS and style). Steps
are chained with timers so that the window paints between them; the session then clears the
project and quits QGIS. Used by tests/e2e/test_desktop.py and `make screenshots`.
"""

import json
import os
import traceback
from pathlib import Path

from qgis.core import QgsProject, QgsVectorLayer
from qgis.PyQt.QtCore import QTimer
from qgis.PyQt.QtWidgets import QApplication
from qgis.utils import iface

OUT = Path(os.environ["AUTOMESH_SESSION_OUT"])
SAMPLE = Path(os.environ["AUTOMESH_SAMPLE"])
STATE = {"steps": [], "errors": []}
KEEP = []


def save(name: str, widget=None) -> None:
    screen = QApplication.primaryScreen()
    pixmap = widget.grab() if widget is not None else screen.grabWindow(0)
    pixmap.save(str(OUT / name), "PNG")
    STATE["steps"].append(f"saved {name}")


def step(function):
    def run():
        try:
            function()
        except Exception:  # the test reads the error from session.json
            STATE["errors"].append(traceback.format_exc())
            finish()
    return run


def later(ms: int, function) -> None:
    QTimer.singleShot(ms, step(function))


def open_dialog():
    import processing
    import qgis.utils
    from qgis.core import QgsApplication

    STATE["plugins"] = sorted(qgis.utils.active_plugins)
    STATE["providers"] = sorted(p.id() for p in QgsApplication.processingRegistry().providers())
    if QgsApplication.processingRegistry().algorithmById("automesh:generatemesh") is None:
        raise RuntimeError("automesh:generatemesh is not registered; is the plugin enabled and loaded?")

    uri = f"file://{SAMPLE}?type=csv&delimiter=,&xField=lon&yField=lat&crs=EPSG:4326"
    layer = QgsVectorLayer(uri, "harbour soundings", "delimitedtext")
    QgsProject.instance().addMapLayer(layer)
    dialog = processing.createAlgorithmDialog("automesh:generatemesh", {
        "INPUT": layer.id(), "Z_FIELD": "depth", "OUTPUT_ADH": str(OUT / "adh.2dm")})
    dialog.resize(900, 720)
    dialog.show()
    KEEP.append(dialog)
    STATE["steps"].append("dialog open")
    later(1500, lambda: save("dialog.png", dialog))
    later(2500, run_dialog)


def run_dialog():
    dialog = KEEP[0]
    dialog.algorithmFinished.connect(lambda ok, results: later(1500, lambda: after_run(ok, results)))
    dialog.runAlgorithm()
    STATE["steps"].append("run started")


def after_run(ok, results):
    dialog = KEEP[0]
    STATE["ok"] = bool(ok)
    STATE["results"] = {k: (v if isinstance(v, (int, float, str)) else str(v)) for k, v in results.items()}
    from qgis.PyQt.QtWidgets import QTextEdit

    log = dialog.findChild(QTextEdit, "txtLog")  # the dialog's Log tab: what the worker thread reported
    STATE["log"] = log.toPlainText() if log is not None else ""
    save("dialog_finished.png", dialog)
    dialog.close()
    layers = []
    for layer in QgsProject.instance().mapLayers().values():
        entry = {"name": layer.name(), "crs": layer.crs().authid(), "type": type(layer).__name__}
        renderer = getattr(layer, "renderer", None)
        if callable(renderer) and renderer() is not None:
            entry["renderer"] = renderer().type()
            from qgis.core import QgsRenderContext

            symbols = renderer().symbols(QgsRenderContext()) if hasattr(renderer(), "symbols") else []
            entry["colours"] = [s.color().name() for s in symbols]
        if type(layer).__name__ == "QgsMeshLayer":
            settings = layer.rendererSettings()
            entry["active_scalar_group"] = settings.activeScalarDatasetGroup()
            entry["faces"] = layer.dataProvider().faceCount()
        layers.append(entry)
    STATE["layers"] = layers
    canvas = iface.mapCanvas()
    canvas.zoomToFullExtent()
    canvas.refresh()
    later(3000, lambda: (save("map.png", iface.mainWindow()), finish()))


def finish():
    (OUT / "session.json").write_text(json.dumps(STATE, indent=2))
    QgsProject.instance().clear()
    QgsProject.instance().setDirty(False)
    QTimer.singleShot(500, iface.actionExit().trigger)


later(2000, open_dialog)
