"""The test harness itself (issue 15): its domains never meet a user's, its processes never
outlive the run, and its executor thread is held while the main thread changes what the
executor waits on or starts a process.
"""
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import ros_fixtures
from ros_fixtures import (DOMAIN_SLOTS, NODE_EXECUTABLE, domain_base, domain_id, node_env,
                          spawn, stop, wait_until)

DOMAIN = domain_id(__name__)
TEST_DIR = Path(__file__).resolve().parent


# ------------------------------------------------------------------ domains

@pytest.mark.parametrize("caller", ["", "0", "1", "7", "42", "61", "95", "100", "101",
                                    "junk"])
def test_test_domains_avoid_42_and_the_callers_domain(caller):
    """For every pid, the block of domains a run uses holds none of 42 (README quick
    start), 62/63 (make demo, make bench) and the caller's ROS_DOMAIN_ID, and stays in
    the valid range 0..101."""
    avoided = {42, 62, 63} | ({int(caller)} if caller.isdigit() else set())
    for pid in range(0, 2000, 7):
        base = domain_base(pid, caller)
        used = {base + slot for slot in DOMAIN_SLOTS.values()}
        assert not used & avoided, (pid, caller, sorted(used))
        assert min(used) >= 1 and max(used) <= 101
    assert len({domain_base(pid, caller) for pid in range(100)}) >= 6  # runs spread


def test_this_runs_domains_avoid_the_environment():
    used = {domain_id(module) for module in DOMAIN_SLOTS}
    assert len(used) == len(DOMAIN_SLOTS)
    assert 42 not in used
    caller = os.environ.get("ROS_DOMAIN_ID", "")
    if caller.isdigit():
        assert int(caller) not in used


def test_a_second_run_at_the_same_time_takes_another_block():
    """Two runs on one machine at once (without network isolation) never share domains:
    a second interpreter importing the harness, with this run's environment and pid (so
    its first choice is this run's block), while this run holds its block, takes another."""
    assert ros_fixtures.DOMAIN_BASE == domain_base()  # this run got its first choice
    code = (f"import os, sys; os.getpid = lambda: {os.getpid()}; "
            f"sys.path.insert(0, {str(TEST_DIR)!r}); import ros_fixtures; "
            f"print(ros_fixtures.DOMAIN_BASE)")
    other = ros_fixtures.run([sys.executable, "-c", code], env=dict(os.environ),
                             timeout=120.0)
    assert other.returncode == 0, other.stderr
    base = int(other.stdout.split()[-1])
    assert base != ros_fixtures.DOMAIN_BASE and base in ros_fixtures.domain_bases()


# ------------------------------------------------------------------ processes

def _gone(pid: int) -> bool:
    """True when ``pid`` no longer runs (no such process, or a zombie)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return True
    return state in ("Z", "X")


CRASHING_RUNNER = textwrap.dedent("""
    import os, signal, subprocess, sys
    sys.path.insert(0, {test_dir!r})
    import ros_fixtures
    node = ros_fixtures.node_process({domain})
    child = ros_fixtures.spawn(["bash", "-c", "sleep 120 & wait"])
    print(node.pid, child.pid, flush=True)
    node.stdout.readline()          # the node is up ("ready")
    os.kill(os.getpid(), {sig})     # no atexit, no finally: as a crash
""")


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGSEGV])
def test_the_watchdog_kills_the_nodes_of_a_crashed_run(sig, tmp_path):
    """A process that spawned an equilibrium_node (and a shell with a child of its own)
    dies by ``sig``: the watchdog kills both process groups, the grandchild included."""
    runner = spawn([sys.executable, "-c", CRASHING_RUNNER.format(
        test_dir=str(TEST_DIR), domain=DOMAIN, sig=int(sig))],
        env=node_env(DOMAIN), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    node_pid, shell_pid = map(int, runner.stdout.readline().split())
    wait_until(lambda: _children(shell_pid), what="the shell's child")
    shell_children = _children(shell_pid)
    runner.wait(30.0)
    assert runner.returncode == -sig, runner.stderr.read()
    for pid in (node_pid, shell_pid, *shell_children):
        wait_until(lambda: _gone(pid), timeout=20.0, what=f"process {pid} to be killed")


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except FileNotFoundError:
        return []
    return [int(p) for p in text.split()]


LEAKY_TEST = textwrap.dedent("""
    import subprocess, sys
    sys.path.insert(0, {test_dir!r})
    import ros_fixtures

    def test_leaves_a_process():
        process = ros_fixtures.spawn(["sleep", "120"])
        open({pid_file!r}, "w").write(str(process.pid))
""")


def test_a_process_a_test_leaves_running_is_killed_and_reported(tmp_path):
    """A test that starts a process and forgets it: conftest kills it when the test ends
    and reports the test as erroneous, naming the command."""
    for name in ("conftest.py", "leftovers.py"):
        (tmp_path / name).write_text((TEST_DIR / name).read_text())
    pid_file = tmp_path / "pid"
    (tmp_path / "test_leaky.py").write_text(LEAKY_TEST.format(
        test_dir=str(TEST_DIR), pid_file=str(pid_file)))
    inner = ros_fixtures.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                              str(tmp_path / "test_leaky.py")], timeout=120.0,
                             cwd=tmp_path, env=node_env(DOMAIN))
    assert "1 passed, 1 error" in inner.stdout, inner.stdout + inner.stderr
    assert "left processes running" in inner.stdout and "sleep" in inner.stdout
    assert _gone(int(pid_file.read_text()))


ESCAPING_TEST = textwrap.dedent("""
    import pathlib, subprocess, time

    def test_starts_a_process_of_its_own():
        subprocess.Popen(["bash", "-c", "sleep 120 & echo $$ $! > {pid_file}; wait"],
                         start_new_session=True)
        pids = pathlib.Path({pid_file!r})
        while not (pids.exists() and pids.read_text().endswith("\\n")):
            time.sleep(0.01)

    def test_another():
        pass
""")


def test_a_process_started_outside_spawn_and_left_fails_the_run_and_is_killed(tmp_path):
    """A process the fixtures do not know (plain Popen, a session of its own, a child of
    its own): when its module ends it is found by the run's marker, reported as an error
    naming it, and killed, its child too; the run exits non-zero."""
    for name in ("conftest.py", "leftovers.py"):
        (tmp_path / name).write_text((TEST_DIR / name).read_text())
    pid_file = tmp_path / "pids"
    (tmp_path / "test_escaping.py").write_text(ESCAPING_TEST.format(pid_file=str(pid_file)))
    inner = ros_fixtures.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                              str(tmp_path / "test_escaping.py")], timeout=120.0,
                             cwd=tmp_path, env=node_env(DOMAIN))
    assert inner.returncode != 0 and "2 passed, 1 error" in inner.stdout, inner.stdout
    assert "test_escaping left processes running" in inner.stdout, inner.stdout
    assert "sleep 120" in inner.stdout, inner.stdout
    for pid in map(int, pid_file.read_text().split()):   # the shell and its sleep
        wait_until(lambda: _gone(pid), timeout=20.0, what=f"process {pid} to be killed")


def _mapped_dds_segments(pid: int) -> set[Path]:
    """The Fast DDS participant segments ``pid`` maps (from /proc/<pid>/maps)."""
    paths = set()
    for line in Path(f"/proc/{pid}/maps").read_text().splitlines():
        path = line.split()[-1]
        if path.startswith("/dev/shm/fastrtps_") and "_port" not in path:
            paths.add(Path(path))
    return paths


def test_a_node_killed_without_goodbye_leaves_nothing_in_dev_shm_nor_in_home():
    """SIGKILL leaves a Fast DDS participant's segment in /dev/shm (no exit handler runs);
    kill_abruptly removes it with its lock file. The node's ROS log went to the run's
    own directory (removed at the end), not to ~/.ros/log."""
    home_logs = Path("~/.ros/log").expanduser()
    # files of earlier runs may carry a pid that this node reuses: only new ones count
    before = set(home_logs.glob("*")) if home_logs.is_dir() else set()
    process = spawn([str(NODE_EXECUTABLE)], env=node_env(DOMAIN), stdout=subprocess.PIPE,
                    stderr=subprocess.STDOUT, text=True)
    while "ready" not in process.stdout.readline():
        assert process.poll() is None, "the node ended before it was ready"
    segments = _mapped_dds_segments(process.pid)
    assert segments and all(path.exists() for path in segments)
    log_dir = Path(os.environ["ROS_LOG_DIR"])
    assert any(str(process.pid) in log.name for log in log_dir.iterdir()), list(log_dir.iterdir())
    assert not set(home_logs.glob(f"*_{process.pid}_*")) - before
    ros_fixtures.kill_abruptly(process)
    assert process.returncode == -signal.SIGKILL
    for path in segments:
        assert not path.exists() and not path.with_name(path.name + "_el").exists(), path


# ------------------------------------------------------------------ the executor thread

def test_no_spin_once_runs_while_a_process_starts_or_a_node_is_destroyed(ros, monkeypatch):
    """The segfault of issue 15 hit the spinner's wait set while the main thread was
    starting a node process. Not reproduced as a segfault here; what a stress run of the
    old harness did show (once in ~5000 rounds) is the same race made visible: the
    executor thread adding a subscription's QoS event handler to its wait set after the
    main thread had destroyed it (InvalidHandle, and the executor thread dead); in C, the
    same race is a use after free. The harness now holds the spinner for every process
    start and every change of the executor's entities. Observed from inside those calls."""
    seen = []

    def observing(original):
        def call(*args, **kwargs):
            with ros._state:
                seen.append((original.__name__, ros._spinning, ros.spins))
            result = original(*args, **kwargs)
            with ros._state:
                seen.append((original.__name__, ros._spinning, ros.spins))
            return result
        return call

    ros_fixtures.Watchdog.start()  # its own Popen happened before
    monkeypatch.setattr(ros_fixtures.subprocess, "Popen",
                        observing(subprocess.Popen))
    client = ros.client("observed_client")
    monkeypatch.setattr(client, "destroy_node", observing(client.destroy_node))
    wait_until(lambda: ros.spins > 5, what="the spinner to run")
    process = spawn([sys.executable, "-c", "pass"])
    process.wait(30.0)
    ros.remove(client)
    assert [name for name, _, _ in seen] == ["Popen", "Popen", "destroy_node",
                                             "destroy_node"]
    assert not any(spinning for _, spinning, _ in seen), seen
    assert seen[0][2] == seen[1][2] and seen[2][2] == seen[3][2]  # no spin in between
    spins = ros.spins
    wait_until(lambda: ros.spins > spins, what="the spinner to resume")


STRESS = textwrap.dedent("""
    import faulthandler, subprocess, sys
    faulthandler.enable()
    sys.path.insert(0, {test_dir!r})
    import numpy as np
    import ros_fixtures
    from diagnostic_msgs.msg import DiagnosticArray
    from rcl_interfaces.srv import GetParameters
    from robust_equilibrium_ros.examples import biped_stance
    ros = ros_fixtures.Ros({domain})
    server = ros_fixtures.in_process_node(ros)
    stance = biped_stance()
    for i in range({rounds}):
        client = ros.client(f"stress_{{i}}")
        service = ros_fixtures.entity(client.create_client, GetParameters,
                                      "/robust_equilibrium/get_parameters")
        # subscriptions bring QoS event handlers: the waitables rclpy's wait set was
        # found adding after another thread had destroyed them (InvalidHandle in
        # event_handler.add_to_wait_set, the executor thread dead)
        subscriptions = [ros_fixtures.entity(client.create_subscription, DiagnosticArray,
                                             "/diagnostics", lambda m: None, 10)
                         for _ in range(3)]
        client.publish_stance(*stance)
        client.send_query(np.zeros((5, 3)))
        ros_fixtures.spawn([sys.executable, "-c", "pass"]).wait()
        ros_fixtures.entity(client.destroy_client, service)
        for subscription in subscriptions:
            ros_fixtures.entity(client.destroy_subscription, subscription)
        ros.remove(client)
    ros_fixtures.reap_all()
    assert ros._thread.is_alive(), "the executor thread died"
    ros.close()
    print("survived", {rounds}, flush=True)
""")


def test_nodes_come_and_go_while_processes_start_and_messages_flow():
    """The situation of the crash, many times over, in a child interpreter (a segfault
    fails this test instead of killing pytest): client nodes added, given entities,
    publishing, destroyed, while processes start and the executor thread answers them."""
    rounds = 120
    child = ros_fixtures.run([sys.executable, "-c", STRESS.format(
        test_dir=str(TEST_DIR), domain=DOMAIN, rounds=rounds)], timeout=300.0,
        env=node_env(DOMAIN))
    assert child.returncode == 0, child.stderr[-3000:]
    assert f"survived {rounds}" in child.stdout
    assert "Fatal Python error" not in child.stderr
    assert "InvalidHandle" not in child.stderr  # no callback ran on a destroyed entity


def test_a_node_runs_in_a_group_of_its_own_and_stop_ends_the_group():
    process = spawn([str(NODE_EXECUTABLE)], env=node_env(DOMAIN), stdout=subprocess.PIPE,
                    stderr=subprocess.STDOUT, text=True)
    while "ready" not in process.stdout.readline():
        assert process.poll() is None, "the node ended before it was ready"
    assert os.getpgid(process.pid) == process.pid != os.getpgid(0)
    code, output = stop(process, signal.SIGTERM)
    assert code == 0, output
    with pytest.raises(ProcessLookupError):
        os.killpg(process.pid, 0)
