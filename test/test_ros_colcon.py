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
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from leftovers import RUN_MARKER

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
                                                           "LOCALHOST",
                                                           RUN_MARKER: os.environ[RUN_MARKER]})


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
                 "--pytest-args -q -p no:cacheprovider test/test_ros_cdr.py")
    assert tested.returncode == 0, tested.stdout + tested.stderr
    result = run(tmp_path, "colcon test-result --verbose")
    assert result.returncode == 0 and " 0 failures" in result.stdout, result.stdout


# ---------------------------------------------------------------- the README's recipes

def readme_recipes() -> list[str]:
    """The command lines of the first code block under '### Recipes' in README.md."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("### Recipes"):]
    lines = section.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("    "))
    block = []
    for line in lines[start:]:
        if not line.startswith("    "):
            break
        block.append(line[4:])
    return block


def verdicts(output: str) -> list[str]:
    """The equilibrium column of the table rows in ``output`` (background jobs' lines
    may be interleaved)."""
    rows = []
    for line in output.splitlines():
        words = line.split()
        try:
            [float(w) for w in words[:3]]
        except ValueError:
            continue
        if len(words) >= 6 and words[3] in ("yes", "no"):
            rows.append(words[3])
    return rows


def test_the_readme_recipes_run_as_written(tmp_path):
    """Every recipe line, unchanged, in one bash (stopping at the first failure), in a
    directory with the clone's config/, with the venv's scripts first on PATH and this
    module's own ROS domain: each does what its comment says."""
    from ros_fixtures import domain_id, run as run_process

    recipes = readme_recipes()
    assert any("--latch" in line for line in recipes) and recipes[-1].startswith("kill")
    (tmp_path / "config").symlink_to(ROOT / "config")
    # a failing line ends the script: its background jobs (nodes, latch) go with it
    # instead of holding the output pipes open until the deadline
    script = ["set -eo pipefail",
              "trap 'status=$?; kill $(jobs -p) 2>/dev/null || true; exit $status' EXIT"]
    for index, line in enumerate(recipes):
        script += [f"echo '::: {index}'", line]
    env = {"PATH": f"{Path(sys.executable).parent}:/usr/bin:/bin", "HOME": str(tmp_path),
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "ROS_DOMAIN_ID": str(domain_id(__name__)),
           "PYTHONPATH": str(ROOT), "PYTHONUNBUFFERED": "1",
           RUN_MARKER: os.environ[RUN_MARKER]}   # what it leaves running is found
    done = run_process(["bash", "-c", "\n".join(script)], timeout=240.0, cwd=tmp_path,
                       env=env)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
    outputs = {}
    for chunk in done.stdout.split("::: ")[1:]:
        number, _, output = chunk.partition("\n")
        outputs[recipes[int(number)].split("#")[0].strip()] = output
    by_start = {command.split(" &")[0][:60]: output for command, output in outputs.items()}

    def output_of(prefix: str) -> str:
        return next(out for command, out in by_start.items() if command.startswith(prefix))
    assert "8 contacts in frame 'world' published" in output_of(
        "equilibrium_query --timeout 30 --stance")
    assert verdicts(output_of("equilibrium_query 0,0 0.3,0")) == ["yes", "no"]
    # the line of the JSON answer (the background --latch may print into this chunk)
    (line,) = [line for line in output_of("equilibrium_query --json").splitlines()
               if line.startswith("[")]
    answers = json.loads(line, parse_constant=lambda c: pytest.fail(f"{c} is not JSON"))
    assert answers[1]["x"] is None and answers[1]["status"] == 1
    assert answers[0]["equilibrium"] is True
    assert (tmp_path / "stance.png").read_bytes()[:4] == b"\x89PNG"
    assert "8 contacts (the node's ~/stance), 2 CoM(s)" in done.stderr
    assert verdicts(output_of("equilibrium_query --timeout 30 --node /robot1")) == ["yes"]
    assert "holding the stance" in done.stdout
    assert "Traceback" not in done.stderr
