"""The README's colcon commands, as written, in a temporary workspace: a user with a Jazzy
install (or this venv's colcon from requirements-colcon.txt) runs them.

    mkdir -p ~/ws/src && ln -s $PWD ~/ws/src/robust_equilibrium_ros && cd ~/ws
    colcon build --packages-select robust_equilibrium_ros
    colcon test --packages-select robust_equilibrium_ros --python-testing pytest
    colcon test-result --verbose
    source install/setup.bash

The test run inside colcon is limited to the fast codec tests (the full suite already runs
outside colcon); the installed console scripts are started from the sourced workspace.
"""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COLCON = Path(sys.executable).parent / "colcon"
PACKAGE = "robust_equilibrium_ros"

pytestmark = pytest.mark.skipif(not COLCON.exists(), reason="colcon not installed "
                                "(make venv installs requirements-colcon.txt)")


def run(workspace: Path, command: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """``command`` in bash in ``workspace``, with this venv's colcon first on PATH."""
    path = f"{COLCON.parent}:/usr/bin:/bin"
    return subprocess.run(["bash", "-c", command], cwd=workspace, capture_output=True,
                          text=True, timeout=timeout, env={"PATH": path, "HOME": str(workspace),
                                                           "ROS_AUTOMATIC_DISCOVERY_RANGE":
                                                           "LOCALHOST"})


def test_the_readme_colcon_commands_work_as_written(tmp_path):
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / PACKAGE).symlink_to(ROOT)
    built = run(tmp_path, f"colcon build --packages-select {PACKAGE}")
    assert built.returncode == 0, built.stdout + built.stderr
    install = tmp_path / "install"
    assert (install / "setup.bash").exists()
    share = install / PACKAGE / "share" / PACKAGE
    assert (share / "package.xml").exists() and (share / "config" / "params.yaml").exists()
    assert (share / "config" / "biped_stance.yaml").exists()
    assert (share / "msg_defs" / "EquilibriumResult.msg").exists()
    assert (share / "msg_defs" / "Stance.msg").exists()
    # `ros2 launch robust_equilibrium_ros equilibrium.launch.py` finds it here, and its
    # default params_file is <share>/config/params.yaml
    assert (share / "launch" / "equilibrium.launch.py").read_text() == (
        ROOT / "launch" / "equilibrium.launch.py").read_text()
    executables = install / PACKAGE / "lib" / PACKAGE
    assert {"equilibrium_node", "equilibrium_demo_client", "equilibrium_query"} <= {
        p.name for p in executables.iterdir()}
    started = run(tmp_path, f"source install/setup.bash && "
                  f"install/{PACKAGE}/lib/{PACKAGE}/equilibrium_query --help")
    assert started.returncode == 0 and "--stance" in started.stdout, started.stderr
    tested = run(tmp_path, f"colcon test --packages-select {PACKAGE} --python-testing pytest "
                 "--pytest-args -q -p no:cacheprovider test/test_cdr.py")
    assert tested.returncode == 0, tested.stdout + tested.stderr
    result = run(tmp_path, "colcon test-result --verbose")
    assert result.returncode == 0 and " 0 failures" in result.stdout, result.stdout
