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


#: C files are split by job; one that outgrows this is doing two
MAX_C_SOURCE_LINES = 700


def test_no_c_source_file_is_over_700_lines():
    sources = []
    for folder, _, names in os.walk(os.path.join(ROOT, "robust_equilibrium_ros")):
        sources += [os.path.join(folder, name) for name in names if name.endswith((".c", ".h"))]
    assert len(sources) >= 10, sources      # the walk found the kernel's files
    lengths = {}
    for path in sources:
        with open(path, encoding="utf-8") as source:
            lengths[os.path.relpath(path, ROOT)] = sum(1 for _ in source)
    too_long = {path: count for path, count in lengths.items() if count > MAX_C_SOURCE_LINES}
    assert not too_long, too_long
