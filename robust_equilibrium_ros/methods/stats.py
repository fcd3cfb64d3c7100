"""The counters a model keeps (``model.stats``); a leaf module.

A method with counters of its own subclasses :class:`ModelStats` with more fields and
names the subclass in its model's ``stats_class``::

    @dataclass
    class PPStats(ModelStats):
        pivots: int = 0            # simplex pivots while tracing the boundary

    class PPModel(PolygonModel):
        stats_class = PPStats

Readers that do not know a method's fields use :meth:`ModelStats.as_dict`.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass
class ModelStats:
    """Counters of one model since it was built.

    Attributes:
        lps: LPs solved (at build and while checking; an ip/ipr refinement is one).
        checks: calls of ``check()``.
        coms_checked: CoMs over all ``check()`` calls.
        build_seconds: wall time of the per-stance build [s].
    """

    lps: int = 0
    checks: int = 0
    coms_checked: int = 0
    build_seconds: float = 0.0

    def as_dict(self) -> dict[str, float]:
        """Every counter by name, a method's own ones included."""
        return asdict(self)
