"""Shared helpers of the benchmark scripts: paths, timers, machine description, tables.

The scripts are modules of the ``benchmarks`` package, run from the repository root as
``python -m benchmarks.<script>``: the root is then on the import path, so they import
this package (``from benchmarks.common import ...``) and the library of the clone
without touching ``sys.path``. A script that starts another one as a child process uses
:func:`module_command` with ``cwd=ROOT``.
"""
from __future__ import annotations

import gc
import importlib.util
import json
import os
import platform
import sys
import time
from datetime import datetime, timezone
from types import ModuleType

import numpy as np

from robust_equilibrium_ros import ContactSet
from robust_equilibrium_ros.examples import FRICTION, MASS, biped_stance, random_stance

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
RESULTS = os.path.join(HERE, "results")


def module_command(script: str, *arguments: str) -> list[str]:
    """``python -m benchmarks.<script> arguments...`` with this interpreter (start it with
    ``cwd=ROOT``); ``script`` is the file name with or without ``.py``."""
    name = os.path.splitext(os.path.basename(script))[0]
    return [sys.executable, "-m", f"benchmarks.{name}", *arguments]


def load_test_helper(name: str) -> ModuleType:
    """test/<name>.py (a reference or generator the tests own and a benchmark reuses),
    loaded from its file: test/ is pytest's folder, not a package (and ``test`` is the
    standard library's name), so it cannot be imported by name. Loaded once."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, os.path.join(ROOT, "test", f"{name}.py"))
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module          # before running it: dataclasses look it up there
    spec.loader.exec_module(module)
    return module


def flat_biped() -> ContactSet:
    """The flat biped of examples.biped_stance at the benchmark protocol's mu and mass."""
    points, normals, _ = biped_stance()
    return ContactSet(points, normals, friction=FRICTION, mass=MASS)


def stances_of(contacts: int | None, count: int, seed: int) -> list[ContactSet]:
    """``count`` held-out random stances of ``contacts`` rectangles (examples.random_stance,
    rng = default_rng([seed, contacts])); the flat biped alone for ``contacts`` None."""
    if contacts is None:
        return [flat_biped()]
    rng = np.random.default_rng([seed, contacts])
    return [random_stance(rng, contacts) for _ in range(count)]


class paused_gc:
    """Context manager: no garbage collection inside a timed region."""

    def __enter__(self):
        self._was = gc.isenabled()
        gc.disable()

    def __exit__(self, *exc):
        if self._was:
            gc.enable()


def time_call(function, loops: int = 1) -> float:
    """Seconds per call of ``function()``, averaged over ``loops`` back-to-back calls."""
    with paused_gc():
        started = time.perf_counter()
        for _ in range(loops):
            function()
        return (time.perf_counter() - started) / loops


def paced_ticks(count: int, rate: float):
    """``range(count)``, each index given at its tick of a ``rate`` [Hz] clock from now
    (perf_counter); a late tick is given at once and the clock keeps its schedule, so
    the mean rate stays ``rate``."""
    next_time = time.perf_counter()
    for index in range(count):
        next_time += 1.0 / rate
        delay = next_time - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        yield index


def median(values) -> float:
    values = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.median(values)) if values else float("nan")


def code_version() -> str:
    """The measured code: BENCH_CODE_VERSION if set, else git HEAD (+ dirty core files)."""
    if os.environ.get("BENCH_CODE_VERSION"):
        return os.environ["BENCH_CODE_VERSION"]
    import subprocess
    try:
        head = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--",
                                "robust_equilibrium_ros"], capture_output=True, text=True,
                               timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if not head:
        return "unknown"
    return head + (" + uncommitted changes in robust_equilibrium_ros/" if dirty else "")


def machine() -> dict:
    """What the numbers were measured on."""
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions = {}
    for name in ("numpy", "scipy", "highspy", "pycddlib", "proxsuite", "hpp-centroidal-dynamics"):
        try:
            from importlib.metadata import version
            versions[name] = version(name)
        except Exception:           # noqa: BLE001 - only informative
            versions[name] = "absent"
    return {
        "date_utc": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None,
        "python": platform.python_version(),
        "versions": versions,
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE", "unset"),
        "code": code_version(),
    }


def machine_line(info: dict) -> str:
    load = info.get("load_average")
    load_text = ", load avg " + " ".join(f"{x:.2f}" for x in load) if load else ""
    versions = ", ".join(f"{k} {v}" for k, v in info["versions"].items())
    return (f"code {info.get('code', 'unknown')}; {info['date_utc']}; {info['cpu']}, "
            f"{info['cores']} cores{load_text}; "
            f"Python {info['python']}; {versions}; OPENBLAS_CORETYPE={info['OPENBLAS_CORETYPE']}")


def markdown_table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    for row in rows:
        lines.append("| " + " | ".join(str(cell) for cell in row) + " |")
    return "\n".join(lines)


def fmt_time(seconds: float) -> str:
    """Human units: ns / us / ms / s."""
    if seconds is None or not np.isfinite(seconds):
        return "n/a"
    if seconds < 1e-6:
        return f"{seconds * 1e9:.0f} ns"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.1f} us"
    if seconds < 1:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.2f} s"


def fmt_ratio(value: float) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{value:.2f}x"


def write_results(name: str, data: dict, markdown: str) -> tuple[str, str]:
    os.makedirs(RESULTS, exist_ok=True)
    json_path = os.path.join(RESULTS, f"{name}.json")
    md_path = os.path.join(RESULTS, f"{name}.md")
    with open(json_path, "w") as handle:
        json.dump(data, handle, indent=1, default=_json_default)
    with open(md_path, "w") as handle:
        handle.write(markdown.rstrip() + "\n")
    return json_path, md_path


def _json_default(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.bool_):
        return bool(value)
    return str(value)
