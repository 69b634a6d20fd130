"""Link this checkout into your own default QGIS profile as ``automesh`` and enable it
(``install``), or remove that link and disable it (``uninstall``). After ``install``, restart QGIS
once; later changes show after a plugin reload (for example with the Plugin Reloader plugin).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from enable_plugin import set_plugin_enabled  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
NAME = "automesh"


def profile_roots():
    """The default profiles of QGIS 3 and, where present, QGIS 4 on this platform."""
    if sys.platform == "win32":
        base = Path(os.environ.get("APPDATA", Path.home() / "AppData" / "Roaming")) / "QGIS"
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Application Support" / "QGIS"
    else:
        base = Path(os.environ.get("XDG_DATA_HOME", Path.home() / ".local" / "share")) / "QGIS"
    roots = [base / "QGIS3" / "profiles" / "default"]
    if (base / "QGIS4").exists():
        roots.append(base / "QGIS4" / "profiles" / "default")
    return roots


def install() -> None:
    for profile in profile_roots():
        plugins = profile / "python" / "plugins"
        plugins.mkdir(parents=True, exist_ok=True)
        link = plugins / NAME
        if link.is_symlink() or not link.exists():
            if link.is_symlink():
                link.unlink()
            link.symlink_to(ROOT, target_is_directory=True)
        elif link.resolve() != ROOT:
            raise SystemExit(f"{link} exists and is not a link to this checkout; remove it first")
        set_plugin_enabled(profile / "QGIS" / "QGIS3.ini", NAME, True)
        print(f"linked {link} -> {ROOT} and enabled it; restart QGIS")


def uninstall() -> None:
    for profile in profile_roots():
        link = profile / "python" / "plugins" / NAME
        if link.is_symlink():
            link.unlink()
            print(f"removed {link}")
        ini = profile / "QGIS" / "QGIS3.ini"
        if ini.exists():
            set_plugin_enabled(ini, NAME, False)


if __name__ == "__main__":
    {"install": install, "uninstall": uninstall}.get(sys.argv[1] if len(sys.argv) > 1 else "", lambda: sys.exit(
        "usage: install.py install|uninstall"))()
