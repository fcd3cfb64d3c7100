"""What a test run could leave behind on the machine, found and removed (no rclpy here).

Processes: :func:`mark_this_run` (conftest, once per pytest session) puts ``RUN_MARKER``
in this process's environment; every process the run starts inherits it (children,
grandchildren, a process that left its group or its parent: the environment goes with
it), so :func:`processes_of_this_run` finds them all by reading ``/proc/<pid>/environ``.

Fast DDS shared memory: a participant keeps its segment ``/dev/shm/fastrtps_<guid>`` and
the lock file ``fastrtps_<guid>_el`` open while it lives and removes them on an orderly
exit; a process killed with SIGKILL leaves both behind for good (the ``fastrtps_port*``
segments are shared by every participant on a port and reclaimed by Fast DDS itself).
:func:`participant_segments` lists a process's own, :func:`remove_segments` removes them
once it is gone.
"""
from __future__ import annotations

import os
import signal
import time
import uuid
from pathlib import Path

#: the environment variable that marks the processes of one pytest session
RUN_MARKER = "ROBUST_EQUILIBRIUM_TEST_RUN"
SHM = Path("/dev/shm")


def mark_this_run() -> str:
    """Give this process (and so every process it starts from now on) a new run marker."""
    os.environ[RUN_MARKER] = f"{os.getpid()}-{uuid.uuid4().hex}"
    return os.environ[RUN_MARKER]


def process_state(pid: int) -> str | None:
    """The state letter of process ``pid`` (R, S, Z...), None when there is none."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return None


def command_line(pid: int) -> str:
    try:
        raw = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return "?"
    return raw.replace(b"\0", b" ").decode(errors="replace").strip()[:300]


def processes_of_this_run(exclude=()) -> dict[int, str]:
    """{pid: command line} of the live processes (zombies are not) that carry this
    process's run marker, but this process and the pids in ``exclude``."""
    marker = f"{RUN_MARKER}={os.environ.get(RUN_MARKER, '')}".encode()
    skip = {os.getpid(), *exclude}
    found = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) in skip:
            continue
        try:
            environment = Path(f"/proc/{entry}/environ").read_bytes()
        except OSError:  # gone meanwhile, or not ours to read
            continue
        if marker in environment.split(b"\0") and process_state(int(entry)) not in (
                None, "Z", "X"):
            found[int(entry)] = command_line(int(entry))
    return found


def kill_processes_left(exclude=(), grace: float = 10.0) -> dict[int, str]:
    """The processes of this run still alive after up to ``grace`` s (a process just
    killed needs a moment to go; the wait ends as soon as none is left), each then
    killed with SIGKILL; {} when none is left."""
    deadline = time.monotonic() + grace
    left = processes_of_this_run(exclude)
    while left and time.monotonic() < deadline:
        time.sleep(0.05)
        left = processes_of_this_run(exclude)
    for pid in left:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    return left


def group_members(group: int) -> list[int]:
    """The pids of the live processes in process group ``group``."""
    members = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            except (OSError, IndexError):
                continue
            if int(fields[2]) == group:
                members.append(int(entry))
    return members


def participant_segments(pids) -> set[Path]:
    """The Fast DDS participant segments (``/dev/shm/fastrtps_<guid>`` and its ``_el``
    lock file) that the processes ``pids`` hold open (port segments excluded)."""
    segments = set()
    for pid in pids:
        try:
            descriptors = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for descriptor in descriptors:
            try:
                target = Path(os.readlink(f"/proc/{pid}/fd/{descriptor}"))
            except OSError:
                continue
            name = target.name
            if (target.parent == SHM and name.startswith("fastrtps_")
                    and not name.startswith("fastrtps_port") and name.endswith("_el")):
                segments |= {target, target.with_name(name[:-len("_el")])}
    return segments


def remove_segments(segments) -> None:
    """Remove ``segments`` (their owners gone: nothing else creates these names)."""
    for path in segments:
        try:
            path.unlink()
        except OSError:
            pass
