"""What every method shares: the result object, CoM validation, the model interface."""
from __future__ import annotations

import time
from dataclasses import dataclass
from enum import Enum
from functools import cached_property

import numpy as np

from ..cones import (CERTIFIED, INNER, OUTER, cone_generators, force_error_bound, generator_count,
                     outer_friction)
from ..contacts import ContactSet, as_float_array
from ..dynamic import (MAX_ACCELERATION, DynamicWrench, accelerations_array,
                       acceleration_vector, com_vector, finite_scalar, region_keys)
from ..forces import ForceDistribution, as_single_com
from ..lazy import lazy
from ..polygon import BOUNDARY_TOLERANCE, SupportPolygon
from ..query import Answer, Query, Status
from ..wrench import WrenchModel, build_wrench_model, check_emax_against_weight
from .stats import ModelStats


class MarginKind(str, Enum):
    """What ``CheckResult.margin`` means for a method (its ``margin_kind``)."""

    EXACT = "exact"                  # signed distance to the exact region
    CONSERVATIVE = "conservative"    # never more room than there is (ip, ipr)
    NO_MARGIN = "none"               # NaN: the method keeps no region (lp)


#: the short names the methods and their users compare with
EXACT, CONSERVATIVE, NO_MARGIN = MarginKind.EXACT, MarginKind.CONSERVATIVE, MarginKind.NO_MARGIN


@dataclass(frozen=True)
class CheckResult:
    """Verdicts for a batch of CoMs.

    Attributes:
        equilibrium: (n,) bool, the CoM's xy lies in the (robust) support region.
        margin: (n,) float [m], signed distance to the region's boundary as the model
            knows it (+ inside); NaN where the method gives none (lp).
    """

    equilibrium: np.ndarray
    margin: np.ndarray

    def __len__(self) -> int:
        return self.equilibrium.shape[0]


def com_xy(coms) -> np.ndarray:
    """(n, 3) or (n, 2) CoM positions [m] -> (n, 2) float xy; ValueError naming ``coms``."""
    coms = as_float_array(coms, "coms", copy=False, finite=False)  # z may be anything
    if coms.ndim == 1 and coms.shape[0] in (2, 3):
        coms = coms[None, :]
    if coms.ndim != 2 or coms.shape[1] not in (2, 3):
        raise ValueError(f"coms: expected shape (n, 3) or (n, 2), got {coms.shape}")
    xy = coms[:, :2]
    if not np.isfinite(xy).all():
        raise ValueError("coms: contains NaN or inf")
    return np.ascontiguousarray(xy)


class EquilibriumModel:
    """A per-stance equilibrium test. Subclasses implement ``_check_xy``.

    Args:
        stance: the contacts.
        generators: m >= 3 friction-cone generators per contact point.
        emax: force-tracking error bound [N] (Section V); 0 for plain equilibrium.
        linearization: ``"inner"`` (default) or ``"outer"`` friction pyramids.
    """

    name = "base"
    #: what the margins of ``check()`` mean
    margin_kind: MarginKind = EXACT
    #: False when the method keeps no region: support_polygon() then raises
    has_region = True
    #: the type of ``self.stats`` (a method with counters of its own subclasses it)
    stats_class: type[ModelStats] = ModelStats
    #: the cone linearizations the method accepts
    linearizations: tuple[str, ...] = (INNER, OUTER)
    #: True when ``check()`` decides exactly for the linearized cones; False for qf, whose
    #: hull test is about the true cones (contact_forces then asks an exact LP)
    exact_for_pyramids = True
    #: True when the method has a robust variant (emax > 0, Section V); False for qf
    robust = True
    #: the build_model keywords the method takes besides generators, emax and
    #: linearization (pp: projection, tolerance); build_model passes it those only
    options: tuple[str, ...] = ()

    def __init__(self, stance: ContactSet, generators: int = 8, emax: float = 0.0,
                 linearization: str = INNER):
        if not isinstance(stance, ContactSet):
            raise ValueError("stance: expected a ContactSet")
        started = time.perf_counter()
        self.stance = stance
        self._generators = generator_count(generators)
        self._emax = force_error_bound(emax)
        if linearization not in self.linearizations:
            raise ValueError(f"linearization: {self.name} takes one of "
                             f"{', '.join(self.linearizations)}, got {linearization!r}")
        self.linearization = linearization
        self.stats = self.stats_class()
        self._build()
        self.stats.build_seconds = time.perf_counter() - started

    @property
    def revision(self) -> int:
        """Changes whenever the model's region (and so its polygon) changes; a fixed
        model (pp, qf) keeps 0, an incremental one (ip, ipr) counts its refinements."""
        return 0

    @cached_property
    def _scale(self) -> float:
        """A length [m] typical of the stance (its xy extent, at least 0.1 m) for the
        tolerances of LP-based methods and of cdd's polygon."""
        return max(float(np.ptp(self.stance.points[:, :2], axis=0).max()), 0.1)

    @cached_property
    def wrench(self) -> WrenchModel:
        """The GIW matrices of eqs. (2)-(3), built when a method first needs them (qf's
        hull never does)."""
        return build_wrench_model(self.stance, self._generators, self._emax,
                                  self.linearization)

    @property
    def generators(self) -> int:
        """m, generators per friction cone."""
        return self._generators

    @property
    def emax(self) -> float:
        """The force-tracking error bound [N] (Section V)."""
        return self._emax

    def _build(self) -> None:
        """Per-stance preparation (override)."""

    #: True when the method answers non-zero CoM accelerations (dynamic.py)
    answers_accelerations = False

    def check(self, coms, accelerations=None) -> CheckResult:
        """Test a batch of CoM positions, static or with CoM accelerations.

        Args:
            coms: (n, 3) or (n, 2) CoM positions [m] in the stance's frame; z is ignored
                statically (equilibrium does not depend on c_z, eq. 3) and needed with a
                horizontal acceleration.
            accelerations: None (static), or (n, 3) CoM accelerations [m/s^2], one per
                CoM (dynamic.py); rows that are exactly zero get the static answer, bit
                for bit, and with accelerations the margin is the signed distance, at
                the CoM's height, to the CoMs at that height that balance the row's
                acceleration.
        Raises:
            ValueError naming ``coms`` or ``accelerations`` for bad input, and naming the
            method when it cannot answer a non-zero acceleration (ip, ipr, qf).
        """
        if accelerations is not None:
            return self._check_with_accelerations(coms, accelerations)
        xy = com_xy(coms)
        self.stats.checks += 1
        self.stats.coms_checked += xy.shape[0]
        if xy.shape[0] == 0:
            return CheckResult(np.zeros(0, dtype=bool), np.zeros(0))
        return self._check_xy(xy)

    def _check_xy(self, xy: np.ndarray) -> CheckResult:
        raise NotImplementedError

    # ------------------------------------------------------------------ queries
    def answer(self, query: Query, stance: tuple[int, int] = (0, 0)) -> Answer:
        """The per-point answer to ``query`` (query.py), never an exception.

        Per point: status INVALID_COM for a NaN/inf CoM coordinate, and with
        accelerations for a NaN/inf one or one beyond MAX_ACCELERATION [m/s^2];
        ACCELERATION_UNSUPPORTED for a non-zero acceleration on a method that answers
        static equilibrium only; the others through :meth:`check`. When the check fails
        (an EquilibriumError, or anything else), a static batch gives INTERNAL_ERROR on
        every valid point (its points share one region: each alone would fail again); a
        batch with accelerations is checked again point by point (each has its own
        region), INTERNAL_ERROR for those that fail alone too. ``failure`` says why.

        Args:
            query: the CoMs (n, 3) [m] and None or their accelerations (n, 3) [m/s^2].
            stance: the stance's stamp, copied into the answer.
        """
        coms, accelerations = query.coms, query.accelerations
        n = coms.shape[0]
        status = np.zeros(n, dtype=np.uint8)
        valid = np.isfinite(coms).all(axis=1)
        if accelerations is not None:
            valid &= np.isfinite(accelerations).all(axis=1)
            valid &= np.abs(np.where(np.isfinite(accelerations), accelerations, 0.0)).max(
                axis=1) <= MAX_ACCELERATION
        all_valid = bool(valid.all())
        if not all_valid:  # per point: the others still get their answer
            status[~valid] = Status.INVALID_COM
        if accelerations is not None and not self.answers_accelerations:
            moving = valid & accelerations.any(axis=1)
            if moving.any():
                status[moving] = Status.ACCELERATION_UNSUPPORTED
                valid &= ~moving
                all_valid = False
        if accelerations is not None and not valid.any():
            # (a static batch is checked even then: check() counts it, as it always did)
            return Answer(np.zeros(n, dtype=bool), np.full(n, np.nan), status, stance)
        chosen = slice(None) if all_valid else valid
        try:
            result = self.check(coms[chosen], None if accelerations is None
                                else accelerations[chosen])
        except Exception as error:  # noqa: BLE001 - an answer with status 5, never a crash
            failure = f"{type(error).__name__}: {error}"
            if accelerations is None:
                status[valid] = Status.INTERNAL_ERROR
                return Answer(np.zeros(n, dtype=bool), np.full(n, np.nan), status, stance,
                              failure=failure)
            return self._answer_points_alone(coms, accelerations, valid, status, stance,
                                             failure)
        if all_valid:
            return Answer(result.equilibrium, result.margin, status, stance)
        equilibrium, margin = np.zeros(n, dtype=bool), np.full(n, np.nan)
        equilibrium[valid], margin[valid] = result.equilibrium, result.margin
        return Answer(equilibrium, margin, status, stance)

    def _answer_points_alone(self, coms, accelerations, valid, status, stance,
                             failure: str) -> Answer:
        """A batch with accelerations that failed: each valid point on its own."""
        n = coms.shape[0]
        equilibrium, margin = np.zeros(n, dtype=bool), np.full(n, np.nan)
        for i in np.flatnonzero(valid):
            try:
                result = self.check(coms[i:i + 1], accelerations=accelerations[i:i + 1])
                equilibrium[i], margin[i] = result.equilibrium[0], result.margin[0]
            except Exception:  # noqa: BLE001
                status[i] = Status.INTERNAL_ERROR
        return Answer(equilibrium, margin, status, stance, failure=failure)

    def region_tables(self) -> tuple | None:
        """The region as the C kernel reads it (SupportPolygon.distance_tables) when it
        is fixed once built, so that whole static queries can be answered from it in one
        C call (the node's one-call path); None when the model refines its region as it
        answers (ip, ipr) or keeps none (lp)."""
        return None

    def record_checks(self, coms: int) -> None:
        """Count one batch of ``coms`` CoMs answered from :meth:`region_tables` outside
        :meth:`check` (what check would have counted)."""
        self.stats.checks += 1
        self.stats.coms_checked += coms

    def support_polygon(self) -> SupportPolygon:
        """The (robust) support region as the model knows it now."""
        raise NotImplementedError

    # ------------------------------------------------------------------ dynamics
    def _check_with_accelerations(self, coms, accelerations) -> CheckResult:
        """Static rows (a = 0) through ``check``, the others through ``_check_dynamic``."""
        xy = com_xy(coms)
        accelerations = accelerations_array(accelerations, xy.shape[0])
        if xy.shape[0] == 1:
            return self._check_one_acceleration(coms, xy, accelerations[0])
        if xy.shape[0] and (accelerations == accelerations[0]).all():
            return self._check_one_acceleration(coms, xy, accelerations[0])
        moving = accelerations.any(axis=1)
        if not moving.any():
            return self.check(coms)
        self._require_dynamics("accelerations")
        positions = as_float_array(coms, "coms", copy=False, finite=False)
        positions = positions.reshape(xy.shape[0], -1)
        self.stats.checks += 1
        self.stats.coms_checked += xy.shape[0]
        if moving.all():
            return self._check_dynamic(xy, region_keys(positions, accelerations))
        keys = region_keys(positions[moving], accelerations[moving])
        equilibrium = np.empty(xy.shape[0], dtype=bool)
        margin = np.empty(xy.shape[0])
        still = self._check_xy(xy[~moving])
        equilibrium[~moving], margin[~moving] = still.equilibrium, still.margin
        moved = self._check_dynamic(xy[moving], keys)
        equilibrium[moving], margin[moving] = moved.equilibrium, moved.margin
        return CheckResult(equilibrium, margin)

    def _check_one_acceleration(self, coms, xy: np.ndarray, acceleration) -> CheckResult:
        """A batch at one acceleration (the common case): no per-row classification."""
        if not acceleration.any():
            return self.check(coms)
        self._require_dynamics("accelerations")
        keys = np.empty((xy.shape[0], 4))
        keys[:, :3] = acceleration
        if acceleration[0] == 0.0 and acceleration[1] == 0.0:
            keys[:, 3] = 0.0
        elif xy.shape[0] == 1:
            keys[0, 3] = self._one_height(coms)
        else:
            positions = as_float_array(coms, "coms", copy=False, finite=False)
            positions = positions.reshape(xy.shape[0], -1)
            keys = region_keys(positions, keys[:, :3])
        self.stats.checks += 1
        self.stats.coms_checked += xy.shape[0]
        return self._check_dynamic(xy, keys)

    @staticmethod
    def _one_height(coms) -> float:
        """The height [m] of a batch of one CoM, checked like dynamic.region_keys does."""
        positions = as_float_array(coms, "coms", copy=False, finite=False).reshape(-1)
        if positions.shape[0] != 3:
            raise ValueError("coms: horizontal accelerations need the CoM height: expected "
                             "shape (n, 3)")
        if not np.isfinite(positions[2]):
            raise ValueError("coms: a CoM height is NaN or inf")
        return float(positions[2])

    def _check_dynamic(self, xy: np.ndarray, keys: np.ndarray) -> CheckResult:
        """Verdicts for CoMs xy (n, 2) with region keys (n, 4) = (a_x, a_y, a_z, z) of
        dynamic.region_keys (override in methods that answer accelerations)."""
        raise NotImplementedError

    def _require_dynamics(self, field: str) -> None:
        if not self.answers_accelerations:
            raise ValueError(f"{field}: method {self.name!r} answers static equilibrium only "
                             "(a = 0); use method 'pp' or 'lp' for CoM accelerations")

    def _dynamic_support_polygon(self, acceleration, height) -> SupportPolygon | None:
        """None for a = 0 (the caller's static polygon), else the dynamic region."""
        if acceleration is None:
            return None
        acceleration = acceleration_vector(acceleration)
        if not acceleration.any():
            return None
        self._require_dynamics("acceleration")
        if acceleration[0] != 0.0 or acceleration[1] != 0.0:
            if height is None:
                raise ValueError("height: a horizontal acceleration needs the CoM height [m]")
            height = finite_scalar(height, "height")
        else:
            height = 0.0
        return self._dynamic_region(np.array([*acceleration, height]))

    def _dynamic_region(self, key: np.ndarray) -> SupportPolygon:
        raise NotImplementedError

    @cached_property
    def dynamic_wrench(self) -> DynamicWrench:
        """V_w, the robust shift and the moments' origin for the dynamic systems."""
        return DynamicWrench.of(self.wrench)

    def acceleration_polygon(self, com, vertical_acceleration: float = 0.0) -> SupportPolygon:
        """The exact (robust) polygon of feasible horizontal CoM accelerations (a_x, a_y)
        [m/s^2] at ``com`` (3,) [m] for the vertical one a_z [m/s^2] (dynamic.py).

        Raises:
            ValueError naming ``com`` or ``vertical_acceleration``, or the method when it
            answers static equilibrium only.
        """
        self._require_dynamics("acceleration_polygon")
        com = com_vector(com)
        vertical = finite_scalar(vertical_acceleration, "vertical_acceleration")
        acceleration_vector([0.0, 0.0, vertical], "vertical_acceleration")
        return self._acceleration_polygon(com, vertical)

    def _acceleration_polygon(self, com: np.ndarray, vertical: float) -> SupportPolygon:
        return self.dynamic_wrench.acceleration_polygon(com, vertical)

    def max_acceleration(self, com, direction) -> float:
        """The largest alpha >= 0 with alpha * direction a feasible CoM acceleration
        [m/s^2 per unit of direction] at ``com`` (3,) [m]; ``inf`` when unbounded, -1.0
        when even a = 0 is infeasible (the static verdict at ``com``).

        Raises:
            ValueError naming ``com`` or ``direction`` (NaN, inf, zero, wrong shape), or
            the method when it answers static equilibrium only.
        """
        self._require_dynamics("max_acceleration")
        com = com_vector(com)
        direction = acceleration_vector(direction, "direction")
        if not direction.any():
            raise ValueError("direction: must not be zero")
        if not self.check(com[None, :]).equilibrium[0]:
            return -1.0
        self.stats.lps += 1
        return self._max_acceleration(com, direction)

    def _max_acceleration(self, com: np.ndarray, direction: np.ndarray) -> float:
        return self.dynamic_wrench.max_acceleration(com, direction)

    # ------------------------------------------------------- contact forces (forces.py)

    @cached_property
    def _forces(self) -> ForceDistribution:
        """The force problems on the cones the model's verdicts are about: its
        generators and linearization (certified: the inner pyramids it answered from)."""
        stance = self.stance
        if self.linearization == CERTIFIED:
            m, linearization = self.stats.generators_used, INNER
        else:               # the wrench model's generators, without its other matrices
            m, linearization = self._generators, self.linearization
        friction = stance.friction if linearization == INNER else \
            outer_friction(stance.friction, m)
        return ForceDistribution(stance, m, friction,
                                 lambda: cone_generators(stance, m, linearization))

    def contact_forces(self, com, acceleration=None, emax=None) -> np.ndarray | None:
        """The contact forces of minimum sum of squares that balance a CoM, or None.

        Newton-Euler with zero angular-momentum rate (eq. 2), each force in its linearized
        cone shifted by the robust apex l_i (Section V-B); the QP is written out in
        force_qp.ContactForceQP. The verdict (None or forces) is the model's own ``check()``
        when it can answer (the model's emax; accelerations only where the method answers
        them, pp and lp; not qf, whose hull test is about the true cones), otherwise an
        exact LP (5) with the robust shift and the acceleration: so ip, ipr and qf answer
        accelerations here too. The forces are re-checked before
        they are returned (residuals <= 1e-6 N and N m, cone slack >= -1e-9 N).

        Args:
            com: (3,) CoM [m] ((2,) when static: c_z plays no role).
            acceleration: (3,) CoM acceleration [m/s^2]; None = static.
            emax: force-tracking error bound [N]; None = the model's.
        Returns:
            (k, 3) forces [N], world frame, in the stance's point order; None when no
            forces balance the CoM.
        """
        if acceleration is not None:    # the checks of check(accelerations=) and the rest
            acceleration = acceleration_vector(acceleration)
        if acceleration is not None and np.shape(com) not in ((3,), (1, 3)):
            raise ValueError(f"com: with an acceleration, expected shape (3,), got "
                             f"{np.shape(com)}")
        com = as_single_com(com)
        if acceleration is not None and not acceleration.any():
            acceleration = None
        emax = self.emax if emax is None else force_error_bound(emax)
        check_emax_against_weight(emax, self.stance.mass * self.stance.gravity)
        if not self._balanced(com, acceleration, emax):
            return None
        return self._forces.forces(com, acceleration, emax)

    def _balanced(self, com, acceleration, emax: float) -> bool:
        if emax == self.emax and self.exact_for_pyramids:
            if acceleration is None:       # check(com[None]) without validating com again
                self.stats.checks += 1
                self.stats.coms_checked += 1
                return bool(self._check_xy(com[None, :2]).equilibrium[0])
            if self.answers_accelerations:
                try:
                    return bool(self.check(com[None], accelerations=acceleration[None])
                                .equilibrium[0])
                except ValueError:      # a variant that refuses them (pp with cdd)
                    pass
        tools = self._forces
        wrench = tools.wrenches(com[None], None if acceleration is None
                                else acceleration[None])[0]
        self.stats.lps += 1
        return tools.lp.feasible(wrench, emax)

    def force_margin(self, coms, accelerations=None) -> np.ndarray:
        """Per CoM, the largest emax [N] at which it is still in robust equilibrium.

        One LP per point (force_margin.WrenchLP.margins, a warm simplex in C after a first
        HiGHS solve): maximize e subject to Newton-Euler
        (eq. 2, static or with the acceleration) with forces f_i = e l_i^1 + G_i beta_i,
        beta >= 0, l_i^1 = (sqrt(2) + mu_i) / mu_i n_i, e free in sign. A negative value
        means the point is not balanced even at emax = 0: -e [N] is the emax-equivalent
        shift of every cone apex *against* its normal that would balance it. +inf: every
        emax balances it (the shifts' wrench is cancelled by internal forces, as in a
        grasp with opposing contacts); -inf: no shift does (its wrench is outside what the
        contact points can produce, e.g. collinear points). ``margin >= model.emax`` is
        the model's verdict, up to rounding on the boundary itself (a CoM the verdict
        accepts within its 1e-9 m tolerance may have a margin of emax - 1e-12 N).

        Args:
            coms: (n, 3) or (n, 2) CoMs [m] ((n, 3) with accelerations).
            accelerations: (n, 3) [m/s^2]; None = static.
        Returns:
            (n,) float [N].
        """
        coms, accelerations = self._coms_and_accelerations(coms, accelerations)
        tools = self._forces
        self.stats.lps += coms.shape[0]
        if accelerations is None:
            if coms.shape[0] == 1:                              # one static CoM
                return tools.static_margin(coms)
            return tools.static_margins(coms)[0]               # xy (n, 2), all finite
        return tools.lp.margins(tools.wrenches(coms, accelerations))

    def static_force_margins(self, coms: np.ndarray) -> np.ndarray:
        """:meth:`force_margin` of static CoMs (n, c >= 2) [m] as a node hands them:
        C-contiguous float64, not validated, NaN for a CoM with a NaN or inf in any of
        its c columns (counted as no LP). One C call on a model whose margin kernel is
        warm (forces.ForceDistribution.static_margins)."""
        values, counted = self._forces.static_margins(coms)
        self.stats.lps += counted
        return values

    @staticmethod
    def _coms_and_accelerations(coms, accelerations):
        if accelerations is None:
            return com_xy(coms), None
        coms = as_float_array(coms, "coms")
        if coms.ndim == 1 and coms.shape[0] == 3:
            coms = coms[None, :]
        if coms.ndim != 2 or coms.shape[1] != 3:
            raise ValueError(f"coms: with accelerations, expected shape (n, 3), got {coms.shape}")
        accelerations = as_float_array(accelerations, "accelerations")
        if accelerations.ndim == 1 and accelerations.shape[0] == 3:
            accelerations = accelerations[None, :]
        if accelerations.shape != coms.shape:
            raise ValueError(f"accelerations: expected shape {coms.shape}, got "
                             f"{accelerations.shape}")
        return coms, accelerations


class PolygonModel(EquilibriumModel):
    """A model whose region is an explicit polygon once built (pp, qf)."""

    _polygon: SupportPolygon
    #: an _around model's build counters until its stats are made (none: the class's)
    _counters: dict | None = None

    @classmethod
    def _around(cls, stance: ContactSet, generators: int, emax: float, linearization: str,
                polygon: SupportPolygon, started: float, counters: dict | None = None,
                **attributes) -> PolygonModel:
        """The model whose ``_build`` would have made ``polygon`` (computed in one C call
        by methods/direct.py), without running it; ``counters`` are the build's own stats
        (pp: pivots, traces, generators_used), ``attributes`` the method's own (pp:
        projection, tolerance, certified). Its ``stats`` object is made when first read."""
        model = object.__new__(cls)
        # plain attributes all (none is a property), stored as items (the cheapest way)
        state = model.__dict__
        state["stance"] = stance
        state["_generators"] = generators
        state["_emax"] = emax
        state["linearization"] = linearization
        state["_polygon"] = polygon
        if counters is not None:
            state["_counters"] = counters
        if attributes:
            state.update(attributes)
        state["_build_seconds"] = time.perf_counter() - started
        return model

    @lazy
    def stats(self) -> ModelStats:
        """An _around model's counters, made on first access (``__init__`` sets them on
        every other model, which hides this)."""
        stats = self.stats_class()
        stats.build_seconds = self.__dict__.pop("_build_seconds", 0.0)
        for name, value in (self.__dict__.pop("_counters", None) or {}).items():
            setattr(stats, name, value)
        return stats

    def region_tables(self) -> tuple:
        return self._polygon.distance_tables()

    def _check_xy(self, xy: np.ndarray) -> CheckResult:
        margin = self._polygon.signed_distance(xy)
        return CheckResult(margin >= -BOUNDARY_TOLERANCE, margin)

    def support_polygon(self, acceleration=None, height=None) -> SupportPolygon:
        """The (robust) support region; with a non-zero ``acceleration`` (3,) [m/s^2],
        the CoMs at ``height`` [m] that balance it (pp; others refuse it)."""
        dynamic = self._dynamic_support_polygon(acceleration, height)
        return self._polygon if dynamic is None else dynamic
