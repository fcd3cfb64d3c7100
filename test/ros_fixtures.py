"""Launch-free harness for the node tests: in-process and subprocess, real DDS, localhost.

Domains: the run picks one block of ten ROS_DOMAIN_IDs (:func:`claim_domain_base`) that
holds neither the README's quick-start domain 42, nor the Makefile's demo/bench domains,
nor the caller's own ``ROS_DOMAIN_ID``, nor another live run's block on this machine; each
test module gets one domain of that block (its slot), and discovery stays on this machine
(ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).

Processes: every subprocess a test starts goes through :func:`spawn`: its own process
group, registered with a watchdog process that kills the group when pytest dies (a crash
included: the watchdog sees its stdin pipe close), and reaped by conftest when the test,
the module or the session ends.

Threads: :class:`Ros` spins its executor on a thread, and pauses it while the main thread
changes what the executor waits on (adding, removing, destroying nodes and entities) or
starts a subprocess: rclpy's wait set is not safe against entities destroyed under it
(test_ros_fixtures has the regression test).
"""
from __future__ import annotations

import contextlib
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import rclpy  # noqa: E402
from rcl_interfaces.srv import (GetParameters, SetParameters,  # noqa: E402
                                SetParametersAtomically)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from robust_equilibrium_ros.ros.client import EquilibriumClient  # noqa: E402
from robust_equilibrium_ros.ros.engine import EquilibriumEngine  # noqa: E402
from robust_equilibrium_ros.ros.node import EquilibriumNode  # noqa: E402
from robust_equilibrium_ros.ros.params import NodeConfig  # noqa: E402

import leftovers  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PARAMS_FILE = ROOT / "config" / "params.yaml"
NODE_EXECUTABLE = Path(sys.executable).parent / "equilibrium_node"
SETUP_PY = ROOT / "setup.py"
#: one slot per test module that talks DDS (domain = base + slot)
DOMAIN_SLOTS = {"test_ros_node": 0, "test_ros_process": 1, "test_ros_params": 2,
                "test_ros_colcon": 3, "test_ros_hardening": 4, "test_ros_fuzz": 5,
                "test_ros_faults": 6, "test_ros_query_tool": 7, "test_ros_usability": 8,
                "test_ros_fixtures": 9}
BLOCK = 10  # domains per run: one per slot
#: domains a test run never uses: the README's quick start, `make demo`, `make bench`
RESERVED_DOMAINS = frozenset({42, 62, 63})
DEFAULT_METHOD = NodeConfig().method  # the node's default (pp)
#: the deadline [s] of every wait for something DDS delivers (a result, a polygon, a
#: service, a node coming up): each wait ends as soon as it arrives, so this only bounds
#: a failure; generous, because a loaded 2-core machine stalls a process for seconds
PATIENCE = 30.0


def domain_bases(caller: str | None = None) -> list[int]:
    """The first ROS_DOMAIN_IDs of the blocks of ``BLOCK`` domains a run may use.

    Blocks are 1-10, 11-20, ..., 91-100 (all below 101, the last domain whose DDS ports
    are valid on Linux); the block holding a reserved domain or the caller's
    ``ROS_DOMAIN_ID`` is never one of them.
    """
    caller = os.environ.get("ROS_DOMAIN_ID", "") if caller is None else caller
    avoid = set(RESERVED_DOMAINS)
    if caller.strip().isdigit():
        avoid.add(int(caller))
    return [base for base in range(1, 100, BLOCK)
            if not avoid & set(range(base, base + BLOCK))]


def domain_base(pid: int | None = None, caller: str | None = None) -> int:
    """The block (:func:`domain_bases`) the pid picks: where :func:`claim_domain_base`
    starts looking."""
    bases = domain_bases(caller)
    return bases[(os.getpid() if pid is None else pid) % len(bases)]


_claimed: list[socket.socket] = []  # the claim lives as long as this process


def claim_domain_base() -> int:
    """A block no other live run on this machine (network namespace) holds: the first
    one from :func:`domain_base` on whose name this process can bind an abstract unix
    socket (the kernel drops the name when the process ends, however it ends: no file
    to clean). With all blocks held, the pid's block (runs then may share domains)."""
    bases = domain_bases()
    start = bases.index(domain_base())
    for base in bases[start:] + bases[:start]:
        claim = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            claim.bind(f"\0robust_equilibrium_ros test domains {base}-{base + BLOCK - 1}")
        except OSError:  # another run holds it
            claim.close()
            continue
        _claimed.append(claim)
        return base
    return domain_base()


#: the run's block, chosen once at import (every module of the run uses the same one)
DOMAIN_BASE = claim_domain_base()


def domain_id(module: str) -> int:
    """The ROS_DOMAIN_ID of test ``module``: the run's base plus the module's slot."""
    return DOMAIN_BASE + DOMAIN_SLOTS[module.rsplit(".", 1)[-1]]


class PatientClient(EquilibriumClient):
    """The package's client with the harness's deadlines (``PATIENCE``) where the client
    has its own short defaults; an explicit ``timeout`` still wins."""

    def wait_result(self, header, timeout: float = PATIENCE):
        return super().wait_result(header, timeout)

    def query(self, coms, timeout: float = PATIENCE):
        return super().query(coms, timeout)

    def wait_polygon(self, stance, timeout: float = PATIENCE):
        return super().wait_polygon(stance, timeout)

    def wait_for_server(self, timeout: float = PATIENCE) -> None:
        super().wait_for_server(timeout)


class Ros:
    """An rclpy context on ``domain`` with an executor spinning on a thread.

    Whatever changes the set of entities the executor waits on, and every subprocess
    start, goes through :meth:`paused`, which holds the spinner between two
    ``spin_once`` calls: rclpy builds its wait set from the entities' C handles, and a
    subscription or client destroyed by another thread while ``spin_once`` waits on them
    crashed the interpreter (issue 15). Use :meth:`add`, :meth:`remove` and
:func:`entity` rather than the executor and node methods directly.
    """

    live: list["Ros"] = []  # the contexts of this process (spawn pauses them all)

    def __init__(self, domain: int):
        self.domain = domain
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.executor = SingleThreadedExecutor(context=self.context)
        self._state = threading.Condition()
        self._pauses = 0        # how many callers hold the spinner
        self._spinning = False  # inside spin_once
        self.spins = 0          # spin_once calls so far (the regression test reads it)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()
        Ros.live.append(self)

    def _spin(self) -> None:
        try:
            while self.context.ok():
                with self._state:
                    while self._pauses and self.context.ok():
                        self._state.wait(0.1)
                    self._spinning = True
                try:
                    self.executor.spin_once(timeout_sec=0.1)
                finally:
                    with self._state:
                        self._spinning = False
                        self.spins += 1
                        self._state.notify_all()
        except ExternalShutdownException:
            pass
        except Exception:  # RCLError "context is not valid": close() raced the wait set
            if self.context.ok():
                raise

    @contextlib.contextmanager
    def paused(self):
        """Hold the spinner (no ``spin_once`` runs) for the body of the ``with``."""
        with self._state:
            self._pauses += 1
        try:
            if self._thread is not threading.current_thread():
                self.executor.wake()  # spin_once returns now, not at its timeout
                with self._state:
                    while self._spinning:
                        self._state.wait()
            yield
        finally:
            with self._state:
                self._pauses -= 1
                self._state.notify_all()

    def add(self, node):
        with self.paused():
            self.executor.add_node(node)
        return node

    def remove(self, node) -> None:
        """Take ``node`` off the executor and destroy it."""
        with self.paused():
            self.executor.remove_node(node)
            node.destroy_node()

    def client(self, name: str = "test_client", **kwargs) -> PatientClient:
        with self.paused():
            node = PatientClient(name, context=self.context, **kwargs)
        return self.add(node)

    def close(self) -> None:
        with self.paused():
            for node in self.executor.get_nodes():
                self.executor.remove_node(node)
                node.destroy_node()
            rclpy.try_shutdown(context=self.context)
        self._thread.join(5.0)
        self.executor.shutdown(timeout_sec=1.0)
        if self in Ros.live:
            Ros.live.remove(self)


@contextlib.contextmanager
def all_paused():
    """Every live :class:`Ros` spinner held (for a subprocess start)."""
    with contextlib.ExitStack() as stack:
        for ros in list(Ros.live):
            stack.enter_context(ros.paused())
        yield


def entity(make, *args, **kwargs):
    """``make(*args, **kwargs)`` with every spinner held: for ``node.create_subscription``,
    ``create_publisher``, ``destroy_subscription``... on a node an executor spins."""
    with all_paused():
        return make(*args, **kwargs)


# ------------------------------------------------------------------ processes

WATCHDOG = r"""
import os, signal, sys, time
signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C is pytest's to handle
groups = set()
for line in sys.stdin:                           # EOF: pytest ended, however it ended
    sign, group = line[0], int(line[1:])
    (groups.add if sign == "+" else groups.discard)(group)
def alive(group):
    try:
        os.killpg(group, 0)
        return True
    except OSError:
        return False
for sig in (signal.SIGTERM, signal.SIGKILL):
    for group in groups:
        try:
            os.killpg(group, sig)
        except OSError:
            pass
    deadline = time.monotonic() + 3.0
    while any(alive(g) for g in groups) and time.monotonic() < deadline:
        time.sleep(0.05)
"""


class Watchdog:
    """A process that kills every registered process group once this process is gone.

    It reads ``+pgid`` / ``-pgid`` lines on its stdin; the kernel closes the pipe when
    this process ends, normally or not (a segfault, SIGKILL), and the watchdog then sends
    SIGTERM, and SIGKILL to what is left after 3 s.
    """

    _process: subprocess.Popen | None = None

    @classmethod
    def start(cls) -> None:
        """Start the watchdog unless it runs."""
        if cls._process is None or cls._process.poll() is not None:
            with all_paused():
                cls._process = subprocess.Popen(
                    [sys.executable, "-c", WATCHDOG], stdin=subprocess.PIPE, text=True,
                    start_new_session=True)  # a terminal's Ctrl-C or SIGHUP spares it

    @classmethod
    def tell(cls, line: str) -> None:
        cls.start()
        cls._process.stdin.write(line + "\n")
        cls._process.stdin.flush()

    @classmethod
    def pid(cls) -> int | None:
        return None if cls._process is None else cls._process.pid


#: processes started by spawn() and not reaped yet, in start order
SPAWNED: list[subprocess.Popen] = []
_next_serial = [0]  # the ``serial`` attribute of the next process spawn() starts


def spawned_so_far() -> int:
    """The serial the next spawned process gets (for :func:`reap_all`)."""
    return _next_serial[0]


def spawn(command, **popen_kwargs) -> subprocess.Popen:
    """``subprocess.Popen(command, ...)`` in a new process group, known to the watchdog
    and reaped by conftest at the end of the test (module, session) that started it."""
    with all_paused():
        process = subprocess.Popen(command, process_group=0, **popen_kwargs)
    Watchdog.tell(f"+{process.pid}")
    process.serial = _next_serial[0]
    _next_serial[0] += 1
    SPAWNED.append(process)
    return process


def run(command, timeout: float = 30.0, **popen_kwargs) -> subprocess.CompletedProcess:
    """``subprocess.run(command, capture_output=True, text=True)`` through :func:`spawn`;
    past ``timeout`` [s] its group is killed and the AssertionError shows what it printed
    (where it was stuck)."""
    process = spawn(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                    **popen_kwargs)
    try:
        output, errors = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        segments = kill_group(process.pid)
        try:  # a process outside the group may still hold the pipes
            output, errors = process.communicate(timeout=10.0)
        except subprocess.TimeoutExpired:
            output, errors = "", ""
        leftovers.remove_segments(segments)
        raise AssertionError(f"{command!r} still running after {timeout} s; its output "
                             f"(tail):\n{output[-3000:]}\nerrors (tail):\n{errors[-3000:]}"
                             ) from None
    finally:
        reap(process)
    return subprocess.CompletedProcess(command, process.returncode, output, errors)


def kill_group(group: int) -> set[Path]:
    """SIGKILL process group ``group``; returns the Fast DDS segments its members held,
    which they no longer can remove (leftovers.remove_segments once they are gone)."""
    segments = leftovers.participant_segments(leftovers.group_members(group))
    try:
        os.killpg(group, signal.SIGKILL)
    except OSError:  # the group is gone
        pass
    return segments


def kill_abruptly(process: subprocess.Popen, timeout: float = 10.0) -> None:
    """SIGKILL ``process``'s group, no goodbye on DDS (its readers stay "alive" for the
    others), and wait for the leader; its shared memory is removed (not left in
    /dev/shm as a real crash leaves it)."""
    segments = kill_group(process.pid)
    process.wait(timeout)
    leftovers.remove_segments(segments)


def reap(process: subprocess.Popen) -> None:
    """Kill ``process``'s group (whatever is left of it) and collect the exit status;
    what it leaves in /dev/shm after a SIGKILL is removed."""
    segments = set()
    try:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(3.0)
        except subprocess.TimeoutExpired:
            pass
        os.killpg(process.pid, 0)  # the leader or its children are still there
        segments = kill_group(process.pid)
    except OSError:  # the group is gone
        pass
    try:
        process.wait(5.0)
    except subprocess.TimeoutExpired:
        pass
    leftovers.remove_segments(segments)
    for stream in (process.stdout, process.stderr, process.stdin):
        if stream is not None:
            stream.close()
    if process in SPAWNED:
        SPAWNED.remove(process)
    if process.returncode is not None and Watchdog.pid() is not None:
        Watchdog.tell(f"-{process.pid}")


def reap_all(since: int = 0) -> list[list[str]]:
    """Reap every process not reaped yet whose serial is ``since`` or later; returns the
    commands of those that were still running."""
    left = []
    for process in [p for p in SPAWNED if p.serial >= since]:
        if process.poll() is None:
            left.append([str(a) for a in process.args])
        reap(process)
    return left


def recording_engine(method: str = DEFAULT_METHOD, **config) -> EquilibriumEngine:
    """The node's engine without DDS, on ``NodeConfig(method=method, **config)``; what it
    logs is kept in its ``logged`` list of (level, message)."""
    logged = []
    engine = EquilibriumEngine(NodeConfig(method=method, **config),
                               lambda level, message: logged.append((level, message)))
    engine.logged = logged
    return engine


def in_process_node(ros: Ros, **overrides) -> EquilibriumNode:
    """The node inside this process, parameters from the defaults plus ``overrides``."""
    overrides.setdefault("method", DEFAULT_METHOD)
    return ros.add(EquilibriumNode(
        context=ros.context,
        parameter_overrides=[Parameter(name, value=value) for name, value in overrides.items()]))


def node_process(domain: int, *extra_args: str, params_file: Path | None = PARAMS_FILE,
                 method: str | None = None) -> subprocess.Popen:
    """``equilibrium_node --ros-args --params-file config/params.yaml`` as a user starts it."""
    command = [str(NODE_EXECUTABLE), "--ros-args"]
    if params_file is not None:
        command += ["--params-file", str(params_file)]
    if method:
        command += ["-p", f"method:={method}"]
    command += list(extra_args)
    return spawn(command, env=node_env(domain), stdout=subprocess.PIPE,
                 stderr=subprocess.STDOUT, text=True)


def node_env(domain: int) -> dict:
    """This process's environment on ``domain``, discovery on localhost only."""
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                PYTHONUNBUFFERED="1")


def stop(process: subprocess.Popen, sig=signal.SIGINT, timeout: float = 10.0) -> tuple[int, str]:
    """Send ``sig``; returns (exit code, output). Kills (and fails later) on a hang."""
    if process.poll() is None:
        process.send_signal(sig)
    try:
        output, _ = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        segments = kill_group(process.pid)
        output, _ = process.communicate()
        leftovers.remove_segments(segments)
        reap(process)
        return -999, output
    reap(process)
    return process.returncode, output


def console_script(name: str, *args: str) -> list[str]:
    """The command of console script ``name`` as pip and colcon install it from this
    checkout's setup.py (``import sys; from MODULE import FUNCTION; sys.exit(FUNCTION())``),
    with this interpreter: an installed script may predate the checkout's entry points."""
    match = re.search(rf'"{re.escape(name)} = ([\w.]+):(\w+)"', SETUP_PY.read_text())
    assert match, f"setup.py declares no console script {name}"
    module, function = match.groups()
    return [sys.executable, "-c",
            f"import sys; from {module} import {function}; sys.exit({function}())", *args]


def handles_signal(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler for ``sig`` (its SigCgt mask in /proc; True
    once it is gone, so that a wait for it ends). Python installs none for SIGTERM: a
    caught SIGTERM says that the script's own code runs."""
    try:
        with open(f"/proc/{pid}/status") as status:
            for line in status:
                if line.startswith("SigCgt:"):
                    return bool(int(line.split()[1], 16) >> (sig - 1) & 1)
    except OSError:
        pass
    return True


def call(node, service_type, name: str, request, timeout: float = PATIENCE):
    """Call a service from a node spun elsewhere; returns the response. ``timeout`` [s]
    bounds the wait for the service (a node process just started may still be importing)
    and then the wait for the answer."""
    with all_paused():
        client = node.create_client(service_type, name)
    try:
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"service {name} not available")
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done():
            if time.monotonic() > deadline:
                raise TimeoutError(f"service {name} did not answer")
            time.sleep(0.005)
        return future.result()
    finally:
        with all_paused():
            node.destroy_client(client)


def set_parameters(node, server: str = "/robust_equilibrium", atomic: bool = False,
                   **values):
    """Set parameters of the server node through ROS; returns the SetParametersResults
    (one per parameter; one for all when ``atomic``)."""
    parameters = [Parameter(name, value=value).to_parameter_msg()
                  for name, value in values.items()]
    if atomic:
        request = SetParametersAtomically.Request(parameters=parameters)
        return [call(node, SetParametersAtomically, f"{server}/set_parameters_atomically",
                     request).result]
    request = SetParameters.Request(parameters=parameters)
    return call(node, SetParameters, f"{server}/set_parameters", request).results


def get_parameters(node, *names: str, server: str = "/robust_equilibrium") -> dict:
    response = call(node, GetParameters, f"{server}/get_parameters",
                    GetParameters.Request(names=list(names)))
    return {name: Parameter.from_parameter_msg(
        type("P", (), {"name": name, "value": value})()).value
        for name, value in zip(names, response.values)}


def wait_until(predicate, timeout: float = PATIENCE, what: str = "condition") -> None:
    """Poll ``predicate`` every 10 ms until it holds; AssertionError after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.01)
