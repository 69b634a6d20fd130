"""Launch QGIS desktop under Xvfb with a fresh profile and the plugin enabled, and run
tools/desktop_session.py in it (the generatemesh dialog on the sample, with screenshots).

    .venv/bin/python tools/desktop.py OUT_FOLDER      (what `make screenshots` runs)
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


class DesktopUnavailableError(RuntimeError):
    """Xvfb or QGIS desktop is not installed."""


def run(out: Path, timeout: int = 240) -> dict:
    """The session's state (``session.json``) plus ``exit_code`` and ``output``."""
    if shutil.which("xvfb-run") is None:
        raise DesktopUnavailableError("xvfb-run is not installed (apt-get install xvfb xauth); `make test` installs it as root")
    if shutil.which("qgis") is None:
        raise DesktopUnavailableError("QGIS desktop (the qgis command) is not installed")
    out = Path(out)
    profile = out / "profiles" / "default"
    (profile / "python" / "plugins").mkdir(parents=True, exist_ok=True)
    link = profile / "python" / "plugins" / "automesh"
    if not link.exists():
        link.symlink_to(ROOT)
    (profile / "QGIS").mkdir(parents=True, exist_ok=True)
    (profile / "QGIS" / "QGIS3.ini").write_text(
        "[PythonPlugins]\nautomesh=true\n[qgis]\ncheckVersion=false\n[UI]\nUI/showNewsOnStartup=false\n")
    env = {k: v for k, v in os.environ.items() if k not in ("QT_QPA_PLATFORM", "QGIS_CUSTOM_CONFIG_PATH")}
    env.update({"AUTOMESH_SESSION_OUT": str(out), "AUTOMESH_SAMPLE": str(ROOT / "samples" / "harbour.csv"),
                "PATH": f"{ROOT / '.venv' / 'bin'}:{env.get('PATH', '')}", "XDG_RUNTIME_DIR": str(out)})
    session = out / "session.json"
    if session.exists():
        session.unlink()
    command = ["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24", "qgis", "--profiles-path", str(out),
               "--nologo", "--noversioncheck", "--code", str(ROOT / "tools" / "desktop_session.py")]
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, start_new_session=True)
    try:
        output, _ = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)  # xvfb-run leaves Xvfb behind otherwise
        output, _ = process.communicate()
        raise RuntimeError(f"QGIS did not finish within {timeout} s:\n{output[-3000:]}") from None
    if not session.exists():
        raise RuntimeError(f"the session wrote nothing (exit {process.returncode}):\n{output[-3000:]}")
    state = json.loads(session.read_text())
    state["exit_code"] = process.returncode
    state["output"] = output[-3000:]
    return state


if __name__ == "__main__":
    folder = Path(sys.argv[1] if len(sys.argv) > 1 else "out/desktop")
    folder.mkdir(parents=True, exist_ok=True)
    result = run(folder)
    print(json.dumps({k: v for k, v in result.items() if k != "output"}, indent=2))
    sys.exit(0 if result.get("ok") and not result["errors"] else 1)
