"""Shared test helpers. pytest-qgis starts QGIS for the session; core tests never import it."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

# One profile for every property test, loaded before any test module is imported: no deadline
# and no "too slow" health check (a loaded CI machine is slow, not wrong), the same examples each run.
settings.register_profile("automesh", deadline=None, derandomize=True, max_examples=25,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("automesh")

ROOT = Path(__file__).resolve().parent.parent
TOOLS = ROOT / "tools"
if str(TOOLS) not in sys.path:
    sys.path.insert(0, str(TOOLS))

from automesh.core.engine import pythoncdt_version  # noqa: E402
from automesh.core.remesh import gmsh_version  # noqa: E402
from automesh.core.tasks import dask_version  # noqa: E402

# The optional libraries' tests, skipped with the reason where one cannot run.
needs_gmsh = pytest.mark.skipif(gmsh_version()[0] is None,
                                reason=f"Gmsh cannot run here ({gmsh_version()[1]}); tools/setup.sh installs it")
needs_cdt = pytest.mark.skipif(pythoncdt_version() is None, reason="PythonCDT is not installed (tools/setup.sh does)")
needs_dask = pytest.mark.skipif(dask_version() is None, reason="dask.distributed is not installed (tools/setup.sh does)")


@pytest.fixture(scope="session")
def sample_xyz():
    """The demo sample in local metres (x, y, depth), from the committed generator."""
    import make_sample

    return make_sample.soundings()


def random_xyz(n: int, seed: int = 0, offset=(0.0, 0.0), scale: float = 1000.0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * scale + np.asarray(offset)
    return np.column_stack([xy, rng.random(n) * 10.0])


@pytest.fixture
def uniform_xyz():
    return random_xyz(2000, seed=7)


PLUGIN_NAME = "automesh"


@pytest.fixture(scope="session")
def plugin_parent_dir():
    """The folder that holds the plugin as ``automesh`` (a link in .venv/src, as tools/setup.sh
    makes it), which plays the part of QGIS's plugin folder."""
    import automesh

    folder = Path(automesh.__file__).parent  # not resolved: the link's own name
    assert folder.name == PLUGIN_NAME, f"import the checkout as {PLUGIN_NAME}, not {folder.name}"
    return folder.parent


@pytest.fixture(scope="session")
def automesh_plugin(qgis_app, qgis_processing, plugin_parent_dir):
    """The plugin loaded the way QGIS loads it (metadata, classFactory, initProcessing)."""
    import qgis.utils

    if str(plugin_parent_dir) not in qgis.utils.plugin_paths:
        qgis.utils.plugin_paths.insert(0, str(plugin_parent_dir))
    qgis.utils.updateAvailablePlugins()
    if PLUGIN_NAME not in qgis.utils.active_plugins:
        assert qgis.utils.loadPlugin(PLUGIN_NAME)
        assert qgis.utils.startProcessingPlugin(PLUGIN_NAME)
    return qgis.utils.plugins[PLUGIN_NAME]


@pytest.fixture
def automesh_provider(automesh_plugin):
    """The registered AutoMesh provider (looked up afresh: a test may unload and reload it)."""
    from qgis.core import QgsApplication

    automesh_plugin.initProcessing()
    provider = QgsApplication.processingRegistry().providerById("automesh")
    assert provider is not None
    return provider


def memory_points(xyz, crs="EPSG:32618", with_z=True, depth_field=None, name="points"):
    """A memory point layer from ``xyz (n, 3)``: PointZ, or Point with a ``depth`` field."""
    from qgis.core import QgsFeature, QgsField, QgsGeometry, QgsPoint, QgsVectorLayer

    from automesh.algorithms.compat import FIELD_DOUBLE

    uri = f"{'PointZ' if with_z else 'Point'}?crs={crs}" if crs else ("PointZ" if with_z else "Point")
    layer = QgsVectorLayer(uri, name, "memory")
    provider = layer.dataProvider()
    if depth_field:
        provider.addAttributes([QgsField(depth_field, FIELD_DOUBLE)])
        layer.updateFields()
    features = []
    for x, y, z in np.asarray(xyz, dtype=float).tolist():
        feature = QgsFeature(layer.fields())
        point = QgsPoint(x, y, z) if with_z else QgsPoint(x, y)
        feature.setGeometry(QgsGeometry(point))
        if depth_field:
            feature.setAttributes([None if np.isnan(z) else z])
        features.append(feature)
    provider.addFeatures(features)
    layer.updateExtents()
    assert layer.isValid()
    return layer


def run_qgis_process(*args, timeout=300):
    """Run the checkout's qgis_process wrapper; returns the CompletedProcess."""
    import subprocess

    wrapper = ROOT / ".venv" / "bin" / "qgis_process"
    if not wrapper.exists():
        pytest.skip("no .venv/bin/qgis_process: run `make test`, which sets it up")
    import os

    env = {k: v for k, v in os.environ.items() if k != "QGIS_CUSTOM_CONFIG_PATH"}  # the checkout's profile
    return subprocess.run([str(wrapper), *args], capture_output=True, text=True, timeout=timeout, env=env)
