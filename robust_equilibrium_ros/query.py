"""One query and one answer type through the stack (a leaf: numpy only, no ROS).

A :class:`Query` is what a caller asks: CoM positions and, optionally, one CoM
acceleration per position. An :class:`Answer` is what every path gives back, point by
point: the verdict, the margin, a status and the stamp of the stance that answered. The
node's decoders (``ros/cdr.py``: ``~/query`` and ``~/query_trajectory``) make Queries, the
model answers them (``EquilibriumModel.answer``), the node's writer turns the Answer into
the result cloud (msg_defs/EquilibriumResult.msg documents the statuses on the wire).
"""
from __future__ import annotations

import enum
from dataclasses import dataclass, replace

import numpy as np


class Status(enum.IntEnum):
    """Per-point status of an answer (the ``status`` field of a result point)."""

    ANSWERED = 0
    INVALID_COM = 1      # a NaN/inf CoM coordinate (or acceleration, or |a| > 10^4 m/s^2)
    NO_STANCE = 2
    STANCE_INVALID = 3
    FRAME_MISMATCH = 4
    INTERNAL_ERROR = 5   # the check failed numerically (Answer.failure says how)
    BATCH_TOO_LARGE = 6
    ACCELERATION_UNSUPPORTED = 7   # a non-zero acceleration on a static-only method
    #                                (ip, ipr, qf): use pp or lp


@dataclass(frozen=True)
class Query:
    """CoMs to test, static or with their accelerations.

    Attributes:
        coms: (n, 3) float64 CoM positions [m] in the stance's frame (z up, gravity along
            -z); may be a read-only view of a message's bytes. Rows may hold NaN or inf:
            those points are answered with status INVALID_COM, the others normally.
        accelerations: None (static equilibrium, eq. 3), or (n, 3) float64 CoM
            accelerations [m/s^2], one per CoM (Newton-Euler with zero angular-momentum
            rate, dynamic.py); a zero row is the static question.
    """

    coms: np.ndarray
    accelerations: np.ndarray | None = None

    def __len__(self) -> int:
        return self.coms.shape[0]


@dataclass(frozen=True)
class Answer:
    """The per-point answer to a :class:`Query` (n points, in query order).

    Attributes:
        equilibrium: (n,) bool, in (robust) equilibrium; False unless status is ANSWERED.
        margin: (n,) float64 [m], signed distance to the region's boundary (+ inside);
            NaN unless status is ANSWERED (and for methods that give none, lp).
        status: (n,) uint8 :class:`Status` codes.
        stance: the answering stance's stamp, an opaque pair of ints ((0, 0): none).
        force_margin: None, or (n,) float64 [N], the largest emax that still balances
            each answered point (EquilibriumModel.force_margin; NaN elsewhere).
        failure: why points got INTERNAL_ERROR ('' when none did).
    """

    equilibrium: np.ndarray
    margin: np.ndarray
    status: np.ndarray
    stance: tuple[int, int] = (0, 0)
    force_margin: np.ndarray | None = None
    failure: str = ""

    def __len__(self) -> int:
        return self.status.shape[0]

    @classmethod
    def unanswered(cls, count: int, status: int, stance: tuple[int, int] = (0, 0)) -> Answer:
        """``count`` points that all get ``status`` and no verdict."""
        return cls(np.zeros(count, dtype=bool), np.full(count, np.nan),
                   np.full(count, status, dtype=np.uint8), stance)

    def with_force_margin(self, values: np.ndarray) -> Answer:
        return replace(self, force_margin=values)
