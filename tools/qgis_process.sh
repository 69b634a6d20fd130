#!/usr/bin/env bash
# qgis_process for this checkout: the private profile in .qgis/, headless, this venv's Python.
# Debian's /usr/bin/qgis_process wrapper passes --noversioncheck, which qgis_process 3.22 rejects
# ("Command --noversioncheck not known!"), so the real binary is called directly where it exists.
set -eu
VENV="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ROOT="$(dirname "$VENV")"
export PATH="$VENV/bin:$PATH"
export QGIS_CUSTOM_CONFIG_PATH="${QGIS_CUSTOM_CONFIG_PATH:-$ROOT/.qgis}"
export QT_QPA_PLATFORM="${QT_QPA_PLATFORM:-offscreen}"
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -w "${XDG_RUNTIME_DIR}" ]; then
    export XDG_RUNTIME_DIR="$ROOT/.qgis/runtime"
    mkdir -p "$XDG_RUNTIME_DIR" && chmod 0700 "$XDG_RUNTIME_DIR"
fi
for grass in /usr/lib/grass*/lib; do
    [ -d "$grass" ] && export LD_LIBRARY_PATH="$grass${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
done
if [ -x /usr/bin/qgis_process.bin ]; then
    exec /usr/bin/qgis_process.bin "$@"
fi
exec /usr/bin/qgis_process "$@"
