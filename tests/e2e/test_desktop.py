"""A real QGIS window under Xvfb: the generatemesh dialog run from a fresh profile, the layers it
adds with their styles, and screenshots of the dialog and the map."""

import desktop
import pytest

pytestmark = pytest.mark.slow


def test_the_dialog_runs_and_adds_styled_layers(tmp_path):
    try:
        state = desktop.run(tmp_path)
    except desktop.DesktopUnavailableError as reason:
        pytest.skip(str(reason))
    assert not state["errors"], state["errors"]
    assert state["ok"] is True
    from automesh.core.engine import pythoncdt_version

    if pythoncdt_version():
        assert "triangulation (PythonCDT" in state["log"], "PythonCDT ran in the dialog's worker thread"
    assert state["results"]["OUTPUT_CRS"] == "EPSG:32618"
    layers = {layer["name"]: layer for layer in state["layers"]}
    for name in ("Boundary", "Mesh", "Dropped nodes", "adh"):
        assert name in layers, sorted(layers)
        assert layers[name]["crs"] == "EPSG:32618"
    assert layers["adh"]["type"] == "QgsMeshLayer" and layers["adh"]["faces"] == state["results"]["ELEMENT_COUNT"]
    assert layers["adh"]["active_scalar_group"] >= 0, "bed elevation coloured"
    assert "#e31a1c" in layers["Dropped nodes"]["colours"], "dropped nodes in red"
    assert layers["Mesh"]["renderer"] == "RuleRenderer", "wireframe with poor elements shaded"
    for picture in ("dialog.png", "dialog_finished.png", "map.png"):
        assert (tmp_path / picture).stat().st_size > 10_000, picture
    assert state["exit_code"] == 0, state["output"]
