"""The code passes the linter (ruff: pyflakes F and pycodestyle E/W, line length 100; see
ruff.toml), as ROS 2 packages run flake8 in their tests. ruff comes from requirements.txt."""
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_ruff_finds_no_violation():
    command = [sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format",
               "concise", "robust_equilibrium_ros", "test", "benchmarks", "launch"]
    run = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert "No module named ruff" not in run.stderr, "pip install -r requirements.txt"
    assert run.returncode == 0, run.stdout + run.stderr
