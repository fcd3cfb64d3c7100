"""Adapter to hpp-centroidal-dynamics (the paper authors' C++ library), the reference.

    from benchmarks.hpp_reference import load_hpp, HppEquilibrium
    hpp = load_hpp()            # the module, or None (see ``HPP_IMPORT_ERROR``)
    ref = HppEquilibrium(stance, generators=8, algorithm="PP")   # or "DLP", "LP", "LP2"
    ref.check(coms)             # (n,) bool verdicts, one library call per CoM
    ref.robustness(coms)        # LP/LP2/DLP: the library's robustness (sign = verdict)

Facts about the library that matter here (read from its source, centroidal_dynamics.cpp):
- generators: T1 = normalize(N x e_y) (N x e_x when that is ~0), T2 = N x T1, generator
  j = normalize(N + mu (sin th_j T1 + cos th_j T2)), th_j = pi/4 + 2 pi j / m. In our
  convention (cos phi t1 + sin phi t2, phi = pi/4 + 2 pi j/m) that is phi = pi/2 - th_j =
  pi/4 - 2 pi j/m: the same set of generators, in another order. It only matches when our
  stance uses the default tangents (``tangents=None``): :func:`HppEquilibrium` checks that.
- one scalar mu for all contacts, gravity fixed at 9.81 m/s^2, no emax in the checks.
- PP keeps cdd's H unreduced; ``checkRobustEquilibrium`` (PP only) loops over its rows;
  LP/LP2/DLP answer through ``computeEquilibriumRobustness`` (robustness > 0 inside).
- default LP solver qpOASES (the paper's), warm start on; CLP also compiled in.

Loading: the module needs its shared libraries from ``<site-packages>/cmeel.prefix/lib``.
``make bench`` puts that on LD_LIBRARY_PATH; without it :func:`load_hpp` preloads them with
ctypes. When nothing works, ``load_hpp()`` returns None and ``HPP_IMPORT_ERROR`` says why,
and the benchmarks skip hpp's columns with that message.
"""
from __future__ import annotations

import ctypes
import os
import sysconfig
import time

import numpy as np

from robust_equilibrium_ros.contacts import default_tangents

HPP_IMPORT_ERROR: str | None = None
_MODULE = None
_TRIED = False

# dependency order for the ctypes fallback (each one's needs come before it)
_PRELOAD = ("libboost_container.so.1.90.0", "libboost_graph.so.1.90.0",
            "libboost_python311.so.1.90.0", "libeigenpy.so", "libcdd.so.0",
            "libCoinUtils.so.3", "libClp.so.1", "libqpOASES.so.3.2",
            "libhpp-centroidal-dynamics.so")


def cmeel_lib_dir() -> str:
    return os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix", "lib")


def load_hpp():
    """Import hpp_centroidal_dynamics once; None (and HPP_IMPORT_ERROR) when impossible."""
    global _MODULE, _TRIED, HPP_IMPORT_ERROR
    if _TRIED:
        return _MODULE
    _TRIED = True
    try:
        import hpp_centroidal_dynamics as module
        _MODULE = module
        return module
    except ImportError as first:
        error = first
    lib = cmeel_lib_dir()
    if os.path.isdir(lib):
        try:
            for name in _PRELOAD:
                path = os.path.join(lib, name)
                if os.path.exists(path):
                    ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
            import hpp_centroidal_dynamics as module
            _MODULE = module
            return module
        except (ImportError, OSError) as second:
            error = second
    HPP_IMPORT_ERROR = (f"hpp-centroidal-dynamics not usable ({error}); install it with "
                        f"`make bench` (pip install -r requirements-bench.txt) and run with "
                        f"LD_LIBRARY_PATH={lib}")
    return None


def loaded_cdd_library() -> str:
    """The libcdd file mapped into this process (pycddlib and hpp share one by soname)."""
    try:
        with open("/proc/self/maps") as maps:
            paths = {line.split()[-1] for line in maps if "libcdd.so" in line}
        return ", ".join(sorted(paths)) or "none loaded"
    except OSError:
        return "unknown"


class HppUnavailable(RuntimeError):
    pass


class HppEquilibrium:
    """hpp's Equilibrium object for one of our ContactSets.

    Args:
        stance: a ContactSet with one friction coefficient, gravity 9.81 and the default
            tangents (otherwise the generator sets differ and ValueError is raised).
        generators: generators per contact point.
        algorithm: "PP", "DLP", "LP" or "LP2" (hpp's IP is not implemented).
        solver: "qpoases" (hpp's default, the paper's) or "clp".
        equilibrium: reuse an existing hpp Equilibrium object (same mass and generators),
            as a planner would; None makes one (its construction is not in build_seconds).
    Attributes:
        build_seconds: wall time of ``setNewContacts`` (generators + cdd for PP).
    """

    def __init__(self, stance, generators: int = 8, algorithm: str = "PP",
                 solver: str = "qpoases", equilibrium=None):
        hpp = load_hpp()
        if hpp is None:
            raise HppUnavailable(HPP_IMPORT_ERROR)
        mu = np.unique(stance.friction)
        if mu.size != 1:
            raise ValueError("friction: hpp takes one coefficient for all contacts")
        if abs(stance.gravity - 9.81) > 1e-12:
            raise ValueError("gravity: hpp fixes it at 9.81 m/s^2")
        if not np.allclose(stance.tangents, default_tangents(stance.normals), atol=1e-9):
            raise ValueError("tangents: not the default rule, generators would differ from hpp's")
        self.algorithm = algorithm.upper()
        self._hpp = hpp
        if equilibrium is None:
            solver_enum = {"qpoases": hpp.SolverLP.SOLVER_LP_QPOASES,
                           "clp": hpp.SolverLP.SOLVER_LP_CLP}[solver.lower()]
            equilibrium = hpp.Equilibrium("bench", float(stance.mass), int(generators),
                                          solver_enum)
        self.equilibrium = equilibrium
        algorithm_enum = getattr(hpp.EquilibriumAlgorithm,
                                 f"EQUILIBRIUM_ALGORITHM_{self.algorithm}")
        points = np.ascontiguousarray(stance.points, dtype=float)
        normals = np.ascontiguousarray(stance.normals, dtype=float)
        started = time.perf_counter()
        ok = equilibrium.setNewContacts(points, normals, float(mu[0]), algorithm_enum)
        self.build_seconds = time.perf_counter() - started
        if not ok:
            raise RuntimeError(f"hpp setNewContacts({self.algorithm}) failed")
        self._optimal = hpp.LP_status.LP_STATUS_OPTIMAL

    def check_one(self, com) -> bool:
        """Verdict for one CoM (3,), one library call."""
        if self.algorithm == "PP":
            status, verdict = self.equilibrium.checkRobustEquilibrium(com)
            return bool(verdict)
        status, robustness = self.equilibrium.computeEquilibriumRobustness(com)
        return status == self._optimal and robustness > 0.0

    def check(self, coms) -> np.ndarray:
        coms = _as_coms(coms)
        return np.array([self.check_one(c) for c in coms], dtype=bool)

    def robustness(self, coms) -> np.ndarray:
        """LP/LP2/DLP robustness per CoM (NaN where the LP failed)."""
        coms = _as_coms(coms)
        out = np.full(coms.shape[0], np.nan)
        for i, c in enumerate(coms):
            status, value = self.equilibrium.computeEquilibriumRobustness(c)
            if status == self._optimal:
                out[i] = value
        return out

    def inequalities(self):
        """PP only: (H, h) as hpp stores them (unreduced)."""
        return self.equilibrium.getPolytopeInequalities()


def _as_coms(coms) -> np.ndarray:
    coms = np.asarray(coms, dtype=float)
    if coms.ndim == 1:
        coms = coms[None, :]
    if coms.shape[1] == 2:
        coms = np.column_stack([coms, np.ones(coms.shape[0])])
    return np.ascontiguousarray(coms)
