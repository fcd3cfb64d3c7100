"""colcon build and colcon test of the package, as a user with a Jazzy install runs them.

Everything colcon writes goes to a temporary workspace; the test run inside colcon is
limited to the fast codec tests (the full suite already runs outside colcon).
"""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COLCON = Path(sys.executable).parent / "colcon"

pytestmark = pytest.mark.skipif(not COLCON.exists(), reason="colcon not installed "
                                "(make venv installs requirements-colcon.txt)")


def colcon(workspace: Path, *args: str) -> subprocess.CompletedProcess:
    command = [str(COLCON), "--log-base", str(workspace / "log"), *args[:1],
               "--base-paths", str(ROOT), "--build-base", str(workspace / "build"),
               "--install-base", str(workspace / "install"), *args[1:]]
    return subprocess.run(command, cwd=workspace, capture_output=True, text=True, timeout=240)


def test_colcon_build_and_test(tmp_path):
    built = colcon(tmp_path, "build")
    assert built.returncode == 0, built.stdout + built.stderr
    share = tmp_path / "install" / "robust_equilibrium_ros" / "share" / "robust_equilibrium_ros"
    assert (share / "package.xml").exists() and (share / "config" / "params.yaml").exists()
    assert (share / "msg_defs" / "EquilibriumResult.msg").exists()
    executables = tmp_path / "install" / "robust_equilibrium_ros" / "lib" / "robust_equilibrium_ros"
    assert {"equilibrium_node", "equilibrium_demo_client"} <= {p.name for p in executables.iterdir()}
    tested = colcon(tmp_path, "test", "--python-testing", "pytest", "--pytest-args", "-q",
                    "-p", "no:cacheprovider", "test/test_cdr.py")
    assert tested.returncode == 0, tested.stdout + tested.stderr
    result = subprocess.run([str(COLCON), "--log-base", str(tmp_path / "log"), "test-result",
                             "--test-result-base", str(tmp_path / "build")],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and " 0 failures" in result.stdout, result.stdout
    shutil.rmtree(tmp_path / "build", ignore_errors=True)
