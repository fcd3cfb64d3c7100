"""From raw arrays, or a ContactSet, to a pp or qf model in one C call (_stance.c).

:func:`build_from_arrays` does all of it in one C call (``kernel.stance_model``: the
stance's checks with ContactSet's messages, unit normals, tangents, bitangents, the robust
shifts of Section V, M, L, b, phase 1, the trace from (1, 0), the polygon's tables, and
for a polygon the ContactSet, SupportPolygon and model objects around the result, of the
classes handed to ``kernel.stance_objects`` below). ``build_model(ContactSet(points,
normals, ...), "pp")`` is two C calls: ContactSet's checks and frames
(``kernel.contact_set``), then :func:`model_of_stance` (``kernel.stance_model_framed``:
the rest, from those frames). Both answer the same model, bit for bit; :func:`_model` is
the Python twin of the objects made in C, and the way for the other answers
(test/test_core_direct.py holds the two paths and the twins to each other,
test/test_core_pp_one_call.py the C calls to the numpy path).

Whatever the C calls do not take goes the general way, unchanged: other methods, cdd,
certified cones, arrays that are not float64 and C-contiguous (lists, ints, strided
views), numpy scalars, a qf stance with emax > 0, an unbounded region or a trace that
needs another start direction (tracing.py traces the C call's system then).
"""
from __future__ import annotations

from collections.abc import Callable
from time import perf_counter

import numpy as np

from ..cones import INNER, OUTER, force_error_bound, generator_count
from ..contacts import STANDARD_GRAVITY, ContactSet
from ..kernel import (STANCE_MAX_GENERATORS, StanceCode, StanceMode, stance_model,
                      stance_model_framed, stance_model_values, stance_objects,
                      stance_polygon_framed)
from ..polygon import TABLED_POLYGON_CLASS, SupportPolygon
from ..tracing import SupportSystem, trace_system
from ..wrench import check_emax_against_weight
from .base import EquilibriumModel
from .pp import PPModel
from .qf import QFModel

#: the C call's bound on generators per cone (more goes the general way)
MAX_GENERATORS = STANCE_MAX_GENERATORS
# the C call's modes and codes as plain ints: a comparison with an Enum member costs
# several times more (~1 us over a 20 us build)
_QF = int(StanceMode.QF)
_POLYGON, _CHAIN, _EMPTY = int(StanceCode.POLYGON), int(StanceCode.CHAIN), int(StanceCode.EMPTY)
_TRACE, _NOT_FLAT = int(StanceCode.TRACE), int(StanceCode.NOT_FLAT)
_MODES = {("pp", INNER): int(StanceMode.PP_INNER), ("pp", OUTER): int(StanceMode.PP_OUTER),
          ("qf", INNER): _QF, ("qf", OUTER): _QF}
_INF = float("inf")
_new = object.__new__
# the classes kernel.stance_model makes build_from_arrays' objects of (a polygon's answer:
# ContactSet._checked's stance, SupportPolygon._tabled's polygon, PPModel._traced_around's
# or QFModel._around's model, the very attributes _model below stores)
stance_objects(ContactSet, TABLED_POLYGON_CLASS, PPModel, QFModel, perf_counter)


def builds_in_one_call(method: str = "pp", linearization: str = INNER, emax: float = 0.0,
                       projection: str = "trace", **_) -> bool:
    """True when :func:`build_from_arrays` builds this model (build_model's keywords) in
    its C call: pp traced with inner or outer pyramids, qf without emax. The others (cdd,
    certified, ip, ipr, lp) are better built from a ContactSet (``build_model``)."""
    mode = _MODES.get((method, linearization))
    return (mode is not None and projection == "trace"
            and not (mode == _QF and emax != 0.0))


def _plain_mode(method, generators, emax, linearization):
    """The C call's mode for these build_model arguments when they are the plain ones it
    takes as they are (int generators in range, a float emax >= 0, 0 for qf), else None
    (build_from_arrays spells the same test out)."""
    if type(method) is not str or type(linearization) is not str:
        return None
    mode = _MODES.get((method, linearization))
    if (mode is None or type(generators) is not int or not 3 <= generators <= MAX_GENERATORS
            or type(emax) is not float or not 0.0 <= emax < _INF
            or (mode == _QF and emax != 0.0)):
        return None
    return mode


def build_from_arrays(points, normals, friction=0.3, mass: float = 54.0, tangents=None,
                      gravity: float = STANDARD_GRAVITY, method: str = "pp",
                      generators: int = 8, emax: float = 0.0,
                      linearization: str = INNER) -> EquilibriumModel:
    """``build_model(ContactSet(points, normals, friction, mass, tangents, gravity),
    method, generators, emax, linearization)``, in one C call for pp and qf.

    Args: those of :class:`ContactSet` and :func:`build_model` (units there).
    Returns:
        the model; ``model.stance`` is the ContactSet.
    Raises:
        ValueError naming the field, as ContactSet and build_model do.
    """
    started = perf_counter()
    count = generators
    mode = (_MODES.get((method, linearization))
            if type(method) is str and type(linearization) is str else None)
    if mode is not None and not (type(generators) is int
                                 and 3 <= generators <= MAX_GENERATORS
                                 and type(emax) is float and 0.0 <= emax < _INF):
        # generators or emax to convert first (the general path refuses what is wrong,
        # in its own order)
        try:
            count = generator_count(generators)
            emax = force_error_bound(emax)
        except ValueError:
            mode = None
        if count > MAX_GENERATORS:
            mode = None
    if mode == _QF and emax != 0.0:
        mode = None                    # qf's refusal of emax: the general path's
    answer = None if mode is None else stance_model(points, normals, friction, mass,
                                                    tangents, gravity, count, emax, mode,
                                                    linearization, started)
    if type(answer) is not tuple and answer is not None:
        return answer                  # a polygon: the model, made in C around it
    if answer is None:
        from . import build_model      # (methods/__init__.py imports this module)
        stance = ContactSet(points, normals, friction=friction, mass=mass, tangents=tangents,
                            gravity=gravity)
        return build_model(stance, method, generators, emax, linearization)
    return _around_answer(answer, mass, gravity, count, emax, linearization, mode, started)


def build_from_frames(frames: bytes, k: int, friction=0.3, mass: float = 54.0,
                      gravity: float = STANDARD_GRAVITY, method: str = "pp",
                      generators: int = 8, emax: float = 0.0,
                      linearization: str = INNER) -> EquilibriumModel:
    """:func:`build_from_arrays` of points, normals and tangents (k, 3) given as one
    buffer: ``frames`` holds their float64 values one table after the other (the node's
    stance reader writes them so: its model cache key), read in place by the C call
    (no array made around them). The same model, bit for bit; anything the C call does
    not take goes through :func:`build_from_arrays` on views of ``frames``."""
    build, arguments = frames_builder(friction, mass, gravity, method, generators, emax,
                                      linearization)
    return build(frames, k, *arguments)


def frames_builder(friction=0.3, mass: float = 54.0, gravity: float = STANDARD_GRAVITY,
                   method: str = "pp", generators: int = 8, emax: float = 0.0,
                   linearization: str = INNER) -> tuple[Callable[..., EquilibriumModel],
                                                        tuple]:
    """(build, arguments): ``build(frames, k, *arguments)`` is :func:`build_from_frames`
    of these arguments (the same model), with what depends on them alone (whether the C
    call takes them, its mode) worked out once here, for a caller that builds many
    stances under one set of parameters (the node: once per configuration)."""
    mode = _plain_mode(method, generators, emax, linearization)
    if mode is None:
        return _frames_the_general_way, (friction, mass, gravity, method, generators, emax,
                                         linearization)
    return _plain_frames, (friction, mass, gravity, method, generators, emax, linearization,
                           mode)


def _plain_frames(frames: bytes, k: int, friction, mass, gravity, method: str,
                  generators: int, emax: float, linearization: str,
                  mode: int) -> EquilibriumModel:
    """build_from_frames of arguments the C call takes (``mode``: _plain_mode's)."""
    started = perf_counter()
    answer = stance_model_values(frames, k, friction, mass, gravity, generators, emax, mode,
                                 linearization, started)
    if type(answer) is not tuple and answer is not None:
        return answer                  # a polygon: the model, made in C around it
    if answer is None:
        return _frames_the_general_way(frames, k, friction, mass, gravity, method,
                                       generators, emax, linearization)
    return _around_answer(answer, mass, gravity, generators, emax, linearization, mode,
                          started)


def _frames_the_general_way(frames: bytes, k: int, friction, mass, gravity, method,
                            generators, emax, linearization) -> EquilibriumModel:
    """build_from_frames through build_from_arrays on views of ``frames`` (what the
    frames' C call does not take: it refuses the values, or the arguments are not its)."""
    tables = np.frombuffer(frames, dtype=np.float64, count=9 * k).reshape(3, k, 3)
    return build_from_arrays(tables[0], tables[1], friction, mass, tangents=tables[2],
                             gravity=gravity, method=method, generators=generators,
                             emax=emax, linearization=linearization)


def _around_answer(answer: tuple, mass, gravity, generators: int, emax: float,
                   linearization: str, mode: int, started: float) -> EquilibriumModel:
    """The model around a raw-array C call's answer other than a polygon (its ContactSet
    made around the answer's frames, the way build_from_arrays makes it)."""
    # the stance and the polygon read their arrays from the buffer when first asked
    stance = _new(ContactSet)
    state = stance.__dict__           # ContactSet._checked's, by item stores (cheapest)
    state["_frames"] = answer[1]
    state["_k"] = answer[2]
    state["mass"] = float(mass)
    state["gravity"] = float(gravity)
    return _model(stance, answer, generators, emax, linearization, mode, started)


def model_of_stance(stance: ContactSet, method, generators, emax, linearization,
                    projection, tolerance=1e-3) -> EquilibriumModel | None:
    """build_model's pp (traced, inner or outer) or qf model of a ContactSet in one C call
    on its frames (kernel.stance_model_framed), built around the answer; None when the
    arguments are not the plain ones that call takes (build_model then builds it the
    general way, which refuses what is wrong), or when its answer needs the general path
    (an unbounded region, numerical trouble, a segment or a point; qf: not quasi-flat).
    ``tolerance``: pp's (kept on the model, used by certified cones only)."""
    started = perf_counter()
    mode = _plain_mode(method, generators, emax, linearization)
    if mode is None or projection != "trace" or type(stance) is not ContactSet:
        return None
    weight = stance.mass * stance.gravity
    if emax != 0.0:
        check_emax_against_weight(emax, weight)             # its message
    if tolerance == 1e-3:              # the model's constructor in C (else its twin below)
        answer = stance_model_framed(stance, stance._frames, stance._k, weight, generators,
                                     emax, mode, linearization, started)
        if type(answer) is not tuple:
            return answer              # the model around a polygon, or None
    else:
        answer = stance_polygon_framed(stance._frames, stance._k, weight, generators, emax,
                                       mode)
    if answer is None or answer[0] not in (_POLYGON, _EMPTY):
        return None
    return _model(stance, answer, generators, emax, linearization, mode, started, tolerance)


def _model(stance: ContactSet, answer: tuple, generators: int, emax: float,
           linearization: str, mode: int, started: float,
           tolerance: float = 1e-3) -> EquilibriumModel:
    """The model around a C call's answer (code, buffer, k, v, c, pivots), the codes
    that need Python included (a chain without area, a trace in Python, qf's refusal)."""
    code, buffer, k, v, _, pivots = answer
    traces = 1
    if code == _POLYGON:
        polygon = SupportPolygon._tabled(buffer, 13 * k, v)
    elif code == _EMPTY:
        polygon = SupportPolygon.empty_region()
    elif code == _NOT_FLAT:
        from . import build_model      # (methods/__init__.py imports this module)
        return build_model(stance, "qf", generators, emax)      # raises the qf error
    elif code == _TRACE:
        polygon, pivots, traces = _traced(buffer, k, generators, pivots)
    else:
        chain = np.frombuffer(buffer, count=2 * v, offset=104 * k).reshape(v, 2)
        polygon = SupportPolygon.from_chain(chain)
    if mode == _QF:
        return QFModel._around(stance, generators, emax, linearization, polygon, started)
    return PPModel._traced_around(stance, generators, emax, linearization, polygon, started,
                                  pivots, traces, tolerance)


def _traced(buffer: bytes, k: int, generators: int, pivots: int):
    """(polygon, pivots, traces) of the system the C call left for tracing.py (an
    unbounded region or numerical trouble): its trace counts too."""
    n = k * generators
    system = np.frombuffer(buffer, count=6 * n + 6, offset=104 * k)
    traced = trace_system(SupportSystem(system[:4 * n].reshape(4, n),
                                        system[4 * n:6 * n].reshape(2, n),
                                        system[6 * n:6 * n + 4], system[6 * n + 4:]))
    return traced.polygon, pivots + traced.pivots, traced.traces + 1


__all__ = ["build_from_arrays", "build_from_frames", "builds_in_one_call", "frames_builder",
           "model_of_stance"]
