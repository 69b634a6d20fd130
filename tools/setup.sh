#!/usr/bin/env bash
# Set up everything `make test`, `make demo` and `make package` need, on a fresh Debian 12,
# Debian 13 or Ubuntu machine. Idempotent: a second run only checks and takes seconds.
#
#   1. QGIS and the scientific Python packages from the distribution (root only; else it prints
#      the exact command to run and stops).
#   2. .venv from /usr/bin/python3 with --system-site-packages: the distribution's numpy, scipy,
#      pyproj, shapely and QGIS bindings stay; pip adds the test tools, the plugin's optional
#      dependencies (requirements-optional.txt: PythonCDT, Gmsh), and shapely 2 where the
#      distribution's is older (Debian 12). That shapely is compiled here against the
#      distribution's GEOS: a PyPI wheel brings its own GEOS, whose symbols clash with the GEOS
#      QGIS links, and qgis_process then segfaults in shapely's predicates.
#   3. A private QGIS profile in .qgis/ with the checkout linked in as `automesh` and enabled.
#   4. .venv/bin/qgis_process: a wrapper around the real qgis_process binary.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="$ROOT/.venv"
PROFILES="$ROOT/.qgis"
SYS_PY=/usr/bin/python3
WITH_DESKTOP="${WITH_DESKTOP:-1}"   # also install Xvfb for the desktop window test

say() { printf 'setup: %s\n' "$*"; }

APT_PACKAGES="qgis python3-qgis qgis-providers python3-numpy python3-scipy python3-pyproj python3-shapely python3-venv python3-gdal python3-matplotlib"
BUILD_PACKAGES="libgeos-dev python3-dev gcc"   # only where shapely 2 has to be built
DESKTOP_PACKAGES="xvfb xauth"
# The Gmsh wheel's own libgmsh links these X/OpenGL libraries even when it never opens a window.
GMSH_RUNTIME_PACKAGES="libglu1-mesa libxcursor1 libxinerama1 libxft2"

missing_packages() {
    local pkg missing=""
    for pkg in "$@"; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing="$missing $pkg"
    done
    echo "$missing"
}

# --- 1. system packages -------------------------------------------------------------------------
wanted="$APT_PACKAGES $GMSH_RUNTIME_PACKAGES"
[ "$WITH_DESKTOP" = 1 ] && wanted="$wanted $DESKTOP_PACKAGES"
if ! command -v dpkg-query >/dev/null 2>&1; then
    say "this set-up needs a Debian or Ubuntu system (dpkg/apt); install QGIS >= 3.22 and its Python bindings by hand"
    exit 1
fi
# shellcheck disable=SC2086
missing="$(missing_packages $wanted)"
if [ -n "$missing" ]; then
    if [ "$(id -u)" = 0 ]; then
        say "installing from the distribution:$missing"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        # shellcheck disable=SC2086
        apt-get install -y -qq $missing >/dev/null
    else
        say "missing distribution packages:$missing"
        say "run:  sudo apt-get update && sudo apt-get install -y$missing"
        exit 1
    fi
fi
"$SYS_PY" -c "import qgis.core" 2>/dev/null || { say "$SYS_PY cannot import qgis.core after installing python3-qgis"; exit 1; }
# shapely 2 in the venv, on the same GEOS as QGIS (a wheel's own GEOS crashes qgis_process).
venv_shapely_ok() {
    "$PY" - 2>/dev/null <<'PYCHECK'
import sys
import shapely
from qgis.core import Qgis
geos = tuple(int(v) for v in Qgis.geosVersion().split("-")[0].split(".")[:3])
sys.exit(int(int(shapely.__version__.split(".")[0]) < 2 or shapely.geos_version != geos))
PYCHECK
}
system_shapely_ok() { "$SYS_PY" -c 'import shapely, sys; sys.exit(int(shapely.__version__.split(".")[0]) < 2)' 2>/dev/null; }
if ! system_shapely_ok; then
    # shellcheck disable=SC2086
    missing="$(missing_packages $BUILD_PACKAGES)"
    if [ -n "$missing" ]; then
        if [ "$(id -u)" = 0 ]; then
            say "installing what building shapely 2 needs:$missing"
            DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing >/dev/null
        else
            say "the distribution's shapely is older than 2; to build shapely 2 on its GEOS, run:"
            say "  sudo apt-get install -y$missing"
            exit 1
        fi
    fi
fi

# --- 2. virtual environment ---------------------------------------------------------------------
if [ ! -x "$VENV/bin/python" ]; then
    say "creating .venv from $SYS_PY (with system site packages)"
    "$SYS_PY" -m venv --system-site-packages "$VENV"
fi
PY="$VENV/bin/python"
stamp="$VENV/.requirements.stamp"
want_stamp="$(cat requirements-dev.txt requirements-optional.txt | sha256sum | cut -c1-16)-$("$SYS_PY" -c 'import numpy; print(numpy.__version__)')"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want_stamp" ]; then
    # Pin numpy to the distribution's version so that pip never replaces it: the distribution's
    # GDAL, scipy and QGIS bindings are compiled against it.
    constraints="$VENV/constraints.txt"
    "$SYS_PY" -c 'import numpy; print("numpy==" + numpy.__version__)' > "$constraints"
    say "installing the test tools and the plugin's optional dependencies into .venv"
    "$PY" -m pip install -q --disable-pip-version-check -c "$constraints" -r requirements-dev.txt -r requirements-optional.txt
    if ! system_shapely_ok && ! venv_shapely_ok; then
        say "building shapely 2 against the distribution's GEOS (about 30 s, once)"
        "$PY" -m pip install -q --disable-pip-version-check -c "$constraints" --force-reinstall --no-deps \
            --no-binary shapely "shapely>=2,<2.2"
    fi
    echo "$want_stamp" > "$stamp"
fi
"$PY" - <<'PYCHECK'
import numpy, scipy, shapely, pyproj, qgis.core  # noqa: F401
assert int(shapely.__version__.split(".")[0]) >= 2, "shapely 2 is required"
assert pyproj.__file__.startswith("/usr/"), "pyproj must be the distribution's (shares QGIS's PROJ)"
from qgis.core import Qgis
geos = tuple(int(v) for v in Qgis.geosVersion().split(".")[:2])
assert shapely.geos_version[:2] == geos, f"shapely uses GEOS {shapely.geos_version}, QGIS {geos}"
PYCHECK

# The checkout imports as `automesh` (the plugin's folder name in QGIS) whatever its folder is called.
site="$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
mkdir -p "$VENV/src"
ln -sfn "$ROOT" "$VENV/src/automesh"
echo "$VENV/src" > "$site/automesh-checkout.pth"

# --- 3. private QGIS profile --------------------------------------------------------------------
plugins="$PROFILES/profiles/default/python/plugins"
mkdir -p "$plugins" "$PROFILES/profiles/default/QGIS"
ln -sfn "$ROOT" "$plugins/automesh"
"$PY" "$ROOT/tools/enable_plugin.py" "$PROFILES/profiles/default/QGIS/QGIS3.ini" automesh

# --- 4. qgis_process wrapper --------------------------------------------------------------------
install -m 0755 "$ROOT/tools/qgis_process.sh" "$VENV/bin/qgis_process"
say "ready: .venv ($("$PY" -c 'import qgis.core as q; print("QGIS", q.Qgis.QGIS_VERSION)'))"
