"""From raw arrays to a pp or qf model in one C call (``kernel.stance_polygon``, _stance.c).

``build_model(ContactSet(points, normals, ...), "pp")`` checks the stance in numpy
(~55 us on a biped x 8), then builds pp's system (eqs. 2-3), traces it and tables the
polygon in one C call from the ContactSet's frames (methods/pp.py,
``kernel.stance_polygon_framed``, ~20 us). :func:`build_from_arrays` does all of it in
one C call (the stance's checks with ContactSet's messages, unit normals, tangents, bitangents, the
robust shifts of Section V, M, L, b, phase 1, the trace from (1, 0), the polygon's tables)
and builds the ContactSet and the model around the result. The answer is the same model
(test/test_core_direct.py holds the two paths to each other).

Whatever the C call does not take goes the general way, unchanged: other methods, cdd,
certified cones, arrays that are not float64 and C-contiguous (lists, ints, strided
views), numpy scalars, a qf stance with emax > 0, an unbounded region or a trace that
needs another start direction (tracing.py traces the C call's system then).
"""
from __future__ import annotations

import time

import numpy as np

from ..cones import INNER, OUTER, force_error_bound, generator_count
from ..contacts import STANDARD_GRAVITY, ContactSet
from ..kernel import STANCE_MAX_GENERATORS, StanceCode, StanceMode, stance_polygon
from ..polygon import SupportPolygon
from ..tracing import SupportSystem, trace_system
from . import build_model
from .base import EquilibriumModel
from .pp import PPModel
from .qf import QFModel

#: the C call's bound on generators per cone (more goes the general way)
MAX_GENERATORS = STANCE_MAX_GENERATORS
# the C call's modes and codes as plain ints: a comparison with an Enum member costs
# several times more (~1 us over a 20 us build)
_QF = int(StanceMode.QF)
_POLYGON, _CHAIN = int(StanceCode.POLYGON), int(StanceCode.CHAIN)
_TRACE, _NOT_FLAT = int(StanceCode.TRACE), int(StanceCode.NOT_FLAT)
_MODES = {("pp", INNER): int(StanceMode.PP_INNER), ("pp", OUTER): int(StanceMode.PP_OUTER),
          ("qf", INNER): _QF, ("qf", OUTER): _QF}


def builds_in_one_call(method: str = "pp", linearization: str = INNER, emax: float = 0.0,
                       projection: str = "trace", **_) -> bool:
    """True when :func:`build_from_arrays` builds this model (build_model's keywords) in
    its C call: pp traced with inner or outer pyramids, qf without emax. The others (cdd,
    certified, ip, ipr, lp) are better built from a ContactSet (``build_model``)."""
    mode = _MODES.get((method, linearization))
    return (mode is not None and projection == "trace"
            and not (mode == _QF and emax != 0.0))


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
    started = time.perf_counter()
    mode = _MODES.get((method, linearization))
    fast = mode is not None and not (mode == _QF and emax != 0.0)
    count = generators
    if fast and not (type(generators) is int and 3 <= generators <= MAX_GENERATORS
                     and type(emax) is float and 0.0 <= emax < float("inf")):
        try:
            count = generator_count(generators)
            emax = force_error_bound(emax)
        except ValueError:
            fast = False                # the general path raises, in its own order
        fast = fast and count <= MAX_GENERATORS
    answer = stance_polygon(points, normals, friction, mass, tangents, gravity, count, emax,
                            mode) if fast else None
    if answer is None:
        stance = ContactSet(points, normals, friction=friction, mass=mass, tangents=tangents,
                            gravity=gravity)
        return build_model(stance, method, generators, emax, linearization)
    code, buffer, k, v, _, pivots = answer
    # the stance and the polygon read their arrays from the buffer when first asked
    stance = ContactSet._checked(buffer, k, float(mass), float(gravity))
    if code == _NOT_FLAT:
        return build_model(stance, "qf", count, emax)      # raises the qf error
    if code == _POLYGON:
        polygon, traces = SupportPolygon._tabled(buffer, 13 * k, v), 1
    elif code == _TRACE:
        polygon, pivots, traces = _traced(buffer, k, count, pivots)
    elif code == _CHAIN:
        chain = np.frombuffer(buffer, count=2 * v, offset=104 * k).reshape(v, 2)
        polygon, traces = SupportPolygon.from_chain(chain), 1
    else:
        polygon, traces = SupportPolygon.empty_region(), 1
    if mode == _QF:
        return QFModel._around(stance, count, emax, linearization, polygon, started)
    return PPModel._around(stance, count, emax, linearization, polygon, started,
                           {"pivots": pivots, "traces": traces, "generators_used": count},
                           projection="trace", tolerance=1e-3, certified=None)


def _traced(buffer: bytes, k: int, generators: int, pivots: int):
    """(polygon, pivots, traces) of the system the C call left for tracing.py (an
    unbounded region or numerical trouble): its trace counts too."""
    n = k * generators
    system = np.frombuffer(buffer, count=6 * n + 6, offset=104 * k)
    traced = trace_system(SupportSystem(system[:4 * n].reshape(4, n),
                                        system[4 * n:6 * n].reshape(2, n),
                                        system[6 * n:6 * n + 4], system[6 * n + 4:]))
    return traced.polygon, pivots + traced.pivots, traced.traces + 1


__all__ = ["build_from_arrays", "builds_in_one_call"]
