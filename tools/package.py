"""Build the plugin zip: ``python tools/package.py dist/automesh-<version>.zip``.

The zip's top folder is ``automesh/`` (QGIS's "Install from ZIP" unpacks it into the plugins
folder under that name). It holds what the plugin needs at run time and nothing else: no tests,
benchmarks, tools or development files. Entries are sorted and dated 1980-01-01, so the same
tree gives the same zip.
"""

from __future__ import annotations

import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PLUGIN = "automesh"
INCLUDE = ["metadata.txt", "__init__.py", "LICENSE", "README.md", "automesh_plugin", "algorithms", "core",
           "icons", "models"]
SKIP_PARTS = {"__pycache__", ".ruff_cache", ".pytest_cache", ".hypothesis"}
SKIP_SUFFIXES = {".pyc", ".pyo", ".orig", ".rej", ".tmp"}
SKIP_NAMES = {"ruff.toml"}  # lint settings, not the plugin


def plugin_files(root: Path = ROOT):
    for name in INCLUDE:
        path = root / name
        if path.is_file():
            yield path
        elif path.is_dir():
            for file in sorted(path.rglob("*")):
                if (file.is_file() and not (SKIP_PARTS & set(file.parts)) and file.suffix not in SKIP_SUFFIXES
                        and file.name not in SKIP_NAMES):
                    yield file
        else:
            raise SystemExit(f"package: {name} is missing from {root}")


def build(target: Path, root: Path = ROOT) -> Path:
    target.parent.mkdir(parents=True, exist_ok=True)
    temporary = target.with_suffix(".zip.tmp")
    with zipfile.ZipFile(temporary, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for file in sorted(plugin_files(root)):
            info = zipfile.ZipInfo(f"{PLUGIN}/{file.relative_to(root).as_posix()}", date_time=(1980, 1, 1, 0, 0, 0))
            info.external_attr = 0o644 << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(info, file.read_bytes())
    temporary.replace(target)
    return target


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit("usage: package.py dist/automesh-<version>.zip")
    zip_path = build(Path(sys.argv[1]))
    with zipfile.ZipFile(zip_path) as archive:
        count = len(archive.namelist())
    print(f"wrote {zip_path} ({count} files, {zip_path.stat().st_size:,} bytes)")
