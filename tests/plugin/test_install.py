"""make install / make uninstall: the link in the user's own default profile, enabled."""

import configparser
import os
import subprocess
import sys

from ..conftest import ROOT


def run_install(command, home):
    env = dict(os.environ, HOME=str(home), XDG_DATA_HOME=str(home / ".local" / "share"))
    return subprocess.run([sys.executable, str(ROOT / "tools" / "install.py"), command], env=env,
                          capture_output=True, text=True)


def test_install_links_and_enables_then_uninstall_undoes_it(tmp_path):
    assert run_install("install", tmp_path).returncode == 0
    profile = tmp_path / ".local" / "share" / "QGIS" / "QGIS3" / "profiles" / "default"
    link = profile / "python" / "plugins" / "automesh"
    assert link.is_symlink() and link.resolve() == ROOT.resolve()
    ini = configparser.RawConfigParser()
    ini.optionxform = str
    ini.read(profile / "QGIS" / "QGIS3.ini")
    assert ini.get("PythonPlugins", "automesh") == "true"
    assert run_install("install", tmp_path).returncode == 0, "a second run is harmless"
    assert run_install("uninstall", tmp_path).returncode == 0
    assert not link.exists()
    ini.read(profile / "QGIS" / "QGIS3.ini")
    assert ini.get("PythonPlugins", "automesh") == "false"
