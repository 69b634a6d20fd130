"""The plugin zip: layout, and an algorithm run from an unpacked copy in a fresh profile."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from ..conftest import ROOT

pytestmark = pytest.mark.slow
sys.path.insert(0, str(ROOT / "tools"))


@pytest.fixture(scope="module")
def plugin_zip(tmp_path_factory):
    import package

    return package.build(tmp_path_factory.mktemp("dist") / "automesh-test.zip")


def test_zip_has_automesh_as_top_folder_and_no_development_files(plugin_zip):
    with zipfile.ZipFile(plugin_zip) as archive:
        names = archive.namelist()
    assert all(name.startswith("automesh/") for name in names)
    for needed in ("metadata.txt", "__init__.py", "automesh_plugin/plugin.py", "core/pipeline.py",
                   "icons/automesh.svg", "models/automesh_step_by_step.model3", "LICENSE"):
        assert f"automesh/{needed}" in names
    for unwanted in ("tests/", "bench/", "tools/", ".ci/", "Makefile", ".gitignore", "__pycache__", "samples/"):
        assert not any(unwanted in name for name in names), unwanted


def test_unpacked_zip_runs_an_algorithm_in_a_fresh_profile(plugin_zip, tmp_path):
    plugins = tmp_path / "profiles" / "default" / "python" / "plugins"
    plugins.mkdir(parents=True)
    with zipfile.ZipFile(plugin_zip) as archive:
        archive.extractall(plugins)
    ini = tmp_path / "profiles" / "default" / "QGIS" / "QGIS3.ini"
    ini.parent.mkdir(parents=True)
    ini.write_text("[PythonPlugins]\nautomesh=true\n")
    site = subprocess.run([str(ROOT / ".venv" / "bin" / "python"), "-c",
                           "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True).stdout.strip()
    # Only the unpacked copy can provide `automesh`: no venv on PATH (its .pth would add the
    # checkout); the venv's site-packages come in through PYTHONPATH, which reads no .pth files.
    env = {k: v for k, v in os.environ.items() if not k.startswith(("QGIS", "PYTHON", "VIRTUAL_ENV"))}
    env.update({"PATH": "/usr/bin:/bin", "PYTHONPATH": site, "QGIS_CUSTOM_CONFIG_PATH": str(tmp_path),
                "QT_QPA_PLATFORM": "offscreen", "XDG_RUNTIME_DIR": str(tmp_path)})
    check = subprocess.run(["/usr/bin/python3", "-c", "import automesh"], env=env, capture_output=True)
    assert check.returncode != 0, "the checkout must not be importable in this test"
    binary = "/usr/bin/qgis_process.bin" if Path("/usr/bin/qgis_process.bin").exists() else "qgis_process"
    sample = f"delimitedtext://file://{ROOT}/samples/harbour.csv?type=csv&delimiter=,&xField=lon&yField=lat&crs=EPSG:4326"
    result = subprocess.run([binary, "run", "automesh:generatemesh", "--", f"INPUT={sample}", "Z_FIELD=depth",
                             f"OUTPUT_MESH={tmp_path / 'mesh.gpkg'}"], env=env, capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "ELEMENT_COUNT" in result.stdout and (tmp_path / "mesh.gpkg").exists()
