"""Enable a plugin in a QGIS profile's QGIS3.ini: ``python enable_plugin.py INI NAME [--disable]``.

QGIS keeps enabled Python plugins under ``[PythonPlugins]`` as ``NAME=true``. The file is edited
in place (other sections and keys are kept), so running it twice changes nothing.
"""

import configparser
import sys
from pathlib import Path


def set_plugin_enabled(ini_path: Path, name: str, enabled: bool) -> None:
    config = configparser.RawConfigParser(strict=False, interpolation=None)
    config.optionxform = str  # QGIS keys are case-sensitive
    if ini_path.exists():
        config.read(ini_path, encoding="utf-8")
    if not config.has_section("PythonPlugins"):
        config.add_section("PythonPlugins")
    value = "true" if enabled else "false"
    if config.get("PythonPlugins", name, fallback=None) == value:
        return
    config.set("PythonPlugins", name, value)
    ini_path.parent.mkdir(parents=True, exist_ok=True)
    with open(ini_path, "w", encoding="utf-8") as handle:
        config.write(handle, space_around_delimiters=False)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--disable"]
    if len(args) != 2:
        sys.exit("usage: enable_plugin.py QGIS3.ini PLUGIN_NAME [--disable]")
    set_plugin_enabled(Path(args[0]), args[1], "--disable" not in sys.argv)
