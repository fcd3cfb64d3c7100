"""The result of an LP solve, shared by every backend (a leaf: imports no other module of
the package)."""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np


class LPStatus(str, Enum):
    """How a solve ended."""

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"
    ERROR = "error"      # solver failure, iteration limit, numerical trouble


@dataclass
class LPSolution:
    """Result of ``minimize cost @ x`` subject to the problem's constraints.

    Attributes:
        status: how the solve ended.
        x: the minimizer when ``status`` is OPTIMAL, else None.
        objective: cost @ x at the minimizer (NaN otherwise).
        message: the backend's words when ``status`` is ERROR.
    """

    status: LPStatus
    x: np.ndarray | None = None
    objective: float = float("nan")
    message: str = ""
