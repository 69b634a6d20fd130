"""The core must import and run without QGIS."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent


def test_core_runs_without_importing_qgis(tmp_path):
    (tmp_path / "automesh").symlink_to(ROOT)
    script = (
        "import sys\n"
        "sys.modules['qgis'] = None  # any import of qgis now fails\n"
        "import numpy as np\n"
        "import automesh.core as core\n"
        "from automesh.core import adh, crs\n"
        "rng = np.random.default_rng(0)\n"
        "m = core.generate_mesh(np.c_[rng.random((500, 2)) * 100, rng.random(500)])\n"
        "assert m.triangles.shape[0] > 900\n"
        "assert not any(name == 'qgis' or name.startswith('qgis.') for name in sys.modules if sys.modules[name])\n"
        "print('ok')\n"
    )
    result = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True,
                            env={"PYTHONPATH": str(tmp_path), "PATH": "/usr/bin:/bin"})
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"
