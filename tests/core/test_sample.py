"""The shipped demo sample is what its generator makes."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent


def test_shipped_sample_matches_its_generator():
    result = subprocess.run([sys.executable, str(ROOT / "tools" / "make_sample.py"), "--check"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def test_sample_has_a_narrow_inlet_and_an_island(sample_xyz):
    import make_sample

    x, y = sample_xyz[:, 0], sample_xyz[:, 1]
    assert 2000 < sample_xyz.shape[0] < 6000
    assert make_sample.in_inlet(x, y).sum() > 50
    assert not (make_sample.island_r2(x, y) < 1).any()
    assert (sample_xyz[:, 2] > 0).all()
