"""The console scripts' entry points (setup.py), light: Ctrl-C and SIGTERM during start-up.

``equilibrium_node``, ``equilibrium_query`` and ``equilibrium_demo_client`` import numpy,
scipy, rclpy and the core before their ``main`` runs: ~1 s on a quiet machine, several
under load. A Ctrl-C in that time used to land inside an import as KeyboardInterrupt (a
traceback on the terminal), a SIGTERM killed the process by the signal. Here each script
first installs its SIGINT and SIGTERM handlers (this module imports nothing heavy), then
imports its real ``main`` and runs it; a signal before that ``main`` has installed its own
handling ends the start-up at once with the code the script has when stopped once
running:

- ``equilibrium_node`` (and ``python -m robust_equilibrium_ros``): 0;
- ``equilibrium_query``: 128 + the signal (130 / 143), 0 with ``--watch`` or ``--latch``
  (stopping is how those modes end);
- ``equilibrium_demo_client``: 1 on SIGINT, as its KeyboardInterrupt; 143 on SIGTERM,
  which kills it once running.

What Python itself does before the script's first line (the interpreter's start and its
site imports, ~50 ms here) is out of a script's reach: a Ctrl-C there is Python's own
KeyboardInterrupt.
"""
from __future__ import annotations

import os
import signal
import sys

EXIT_SIGNAL_BASE = 128  # interrupted: 128 + the signal number, as shells report it


def _run(script: str, load_main, exit_code, python_signals_in_main: bool = False) -> int:
    """``load_main()()``; a SIGINT or SIGTERM before that ``main`` installs its own
    handlers (or, with ``python_signals_in_main``, before it is called: Python's default
    handlers are back for it) exits at once with ``exit_code(signum)``, saying so on
    stderr when that is not 0.

    The handler exits from inside the handler rather than raising: an exception raised
    in an extension module's initialization (an import that calls back into Python) may
    come out as another one (pybind11's ``ImportError: initialization failed``). Nothing
    needs cleaning up then: every main installs its handlers before ``rclpy.init``.
    """
    def stop(signum, frame):
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError, RuntimeError):  # RuntimeError: a reentrant flush
                pass
        code = exit_code(signum)
        if code:
            os.write(2, f"{script}: interrupted ({signal.Signals(signum).name})\n".encode())
        os._exit(code)  # no finalization of half-imported extension modules either

    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, stop)
    main = load_main()
    if python_signals_in_main:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    return main()


def _arguments() -> list[str]:
    """The script's own arguments: before ``--ros-args`` (the ROS ones) and ``--``."""
    argv = sys.argv[1:]
    for end in ("--ros-args", "--"):
        if end in argv:
            argv = argv[:argv.index(end)]
    return argv


def ends_by_signal(argv: list[str]) -> bool:
    """Whether ``equilibrium_query``'s arguments ask for a mode that a signal ends with 0
    (``--watch``, ``--latch``, or an abbreviation argparse accepts: no other option of
    the tool starts with ``--w`` or ``--l``)."""
    return any(len(word) > 2 and ("--watch".startswith(word) or "--latch".startswith(word))
               for word in argv)


def _node_main():
    from .node import main
    return main


def _query_main():
    from .query_tool import main
    return main


def _demo_main():
    from .demo_client import main
    return main


def node() -> int:
    """``equilibrium_node`` (and ``python -m robust_equilibrium_ros``)."""
    return _run("equilibrium_node", _node_main, lambda signum: 0)


def query() -> int:
    """``equilibrium_query``."""
    holding = ends_by_signal(_arguments())
    return _run("equilibrium_query", _query_main,
                lambda signum: 0 if holding else EXIT_SIGNAL_BASE + signum)


def demo_client() -> int:
    """``equilibrium_demo_client``: its main ends on KeyboardInterrupt (rclpy's handlers,
    which its rclpy.init installs, chain to Python's), so it gets Python's handlers."""
    return _run("equilibrium_demo_client", _demo_main,
                lambda signum: 1 if signum == signal.SIGINT else EXIT_SIGNAL_BASE + signum,
                python_signals_in_main=True)
