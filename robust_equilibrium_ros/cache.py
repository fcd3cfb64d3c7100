"""An LRU cache of equilibrium models, one per (stance content, model settings).

A controller switches between a handful of stances (left foot, right foot, both feet...);
a planner revisits stances. Building a model costs milliseconds (cdd for pp, the first
LPs for ipr) while a check on a built model costs microseconds, and an ipr model keeps
refining its polygon with every query, so reusing the very same object matters.

The key is everything that changes an answer: the stance's points, normals, tangents,
friction, mass and gravity (:meth:`ContactSet.key`), plus the model settings' key
(method, generators per contact, the force error bound, the cone linearization, ...:
every argument of build_model). Two entries can never be mixed up by a parameter change
because the parameter is part of the key. ROS-free: the settings are any object with
``key()`` and ``build_arguments()`` (:class:`Settings`).

A caller that has the stance as raw contact frames (the node: its stance reader writes
them in C) keys it before anything is built, :meth:`frames_key` (the frames' float64
bytes, exactly, then friction, mass, gravity and the settings' key) with :meth:`fetch`:
a hit costs a dictionary lookup, no ContactSet and no build. Such keys are never equal
to :meth:`key`'s (another length), so the two kinds of entries never mix either.
"""
from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from .contacts import ContactSet
from .methods import EquilibriumModel, build_model

_perf_counter = time.perf_counter


class Settings(Protocol):
    """What the cache needs of the model settings besides the stance (the node's
    ``ModelSettings``, derived from its parameter table in ros/params.py, is one)."""

    def key(self) -> tuple:
        """Everything in the settings that can change an answer, hashable."""

    def build_arguments(self) -> dict:
        """The keywords of :func:`build_model` (method, generators, emax, ...)."""


@dataclass
class CacheStats:
    """Counters since creation. ``build_seconds`` sums the builds of misses."""

    hits: int = 0
    misses: int = 0
    evictions: int = 0
    build_seconds: float = 0.0
    last_build_seconds: float = 0.0
    max_build_seconds: float = 0.0


Builder = Callable[[ContactSet, Settings], EquilibriumModel]


def default_builder(stance: ContactSet, settings: Settings) -> EquilibriumModel:
    """Build with the core registry: ``build_model(stance, settings)``."""
    return build_model(stance, settings)


class ModelCache:
    """Least-recently-used models, at most ``capacity`` of them.

    Args:
        capacity: maximum number of models kept (>= 1).
        builder: how a missing model is built (the core's ``build_model`` by default).
    """

    def __init__(self, capacity: int = 16, builder: Builder = default_builder):
        self._models: OrderedDict[tuple, EquilibriumModel] = OrderedDict()
        self._builder = builder
        self.stats = CacheStats()
        self.capacity = capacity

    @property
    def capacity(self) -> int:
        return self._capacity

    @capacity.setter
    def capacity(self, value: int) -> None:
        if int(value) < 1:
            raise ValueError("capacity: must be >= 1")
        self._capacity = int(value)
        self._evict()

    @property
    def builder(self) -> Builder:
        """How a missing model is built from a ContactSet (for :meth:`fetch`'s callers)."""
        return self._builder

    def __len__(self) -> int:
        return len(self._models)

    @staticmethod
    def key(stance: ContactSet, settings: Settings) -> tuple:
        """The cache key: stance content + model settings."""
        return (stance.key(),) + settings.key()

    @staticmethod
    def stance_parameters(friction: float, mass: float, gravity: float,
                          settings: Settings) -> tuple:
        """The part of a :meth:`frames_key` besides the frames: scalar friction
        coefficient, mass [kg], gravity [m/s^2] and ``settings.key()`` (a caller whose
        parameters change rarely computes it once per change)."""
        return (float(friction), float(mass), float(gravity)) + tuple(settings.key())

    @staticmethod
    def frames_key(frames: bytes, parameters: tuple) -> tuple:
        """The key of a stance given by its contact frames: ``frames`` the native float64
        bytes of its points, normals and tangents (k, 3), one table after the other
        (ros/stance_reader.frames_key), ``parameters`` :meth:`stance_parameters`.

        Exact bytes, not rounded values: two stances a rounding error apart get two
        entries (one build too many), never one model for two different stances. The
        frames and the parameters are everything ``build_model(ContactSet(points,
        normals, friction, mass, tangents, gravity), settings)`` reads."""
        return (frames,) + parameters

    def fetch(self, key: tuple, build: Callable[..., EquilibriumModel], *arguments
              ) -> tuple[EquilibriumModel, bool]:
        """The model cached under ``key`` (:meth:`frames_key`), else
        ``build(*arguments)``'s, cached (the arguments passed on, so that a caller on a
        hot path makes no closure per call).

        Returns:
            (model, hit). A failed build (ValueError, EquilibriumError) propagates and
            caches nothing.
        """
        models = self._models
        model = models.get(key)
        if model is not None:
            models.move_to_end(key)
            self.stats.hits += 1
            return model, True
        started = _perf_counter()
        model = build(*arguments)
        self._count_build(_perf_counter() - started)
        models[key] = model
        if len(models) > self._capacity:
            self._evict()
        return model, False

    def get(self, stance: ContactSet, settings: Settings) -> tuple[EquilibriumModel, bool]:
        """The model for ``stance`` under ``settings``, built on a miss.

        Returns:
            (model, hit). A failed build (ValueError, EquilibriumError) propagates and
            caches nothing.
        """
        return self.fetch(self.key(stance, settings), lambda: self._builder(stance, settings))

    def adopt(self, model: EquilibriumModel, settings: Settings) -> tuple[EquilibriumModel, bool]:
        """The cached model for ``model.stance`` under ``settings`` when there is one (a
        hit: ``model`` is dropped), else ``model`` itself, cached (a miss, its
        ``stats.build_seconds`` counted as the build): for a caller that builds before it
        can have the key (methods/direct.py builds the ContactSet and the model in one C
        call). Returns (model, hit)."""
        key = self.key(model.stance, settings)
        cached = self._models.get(key)
        if cached is not None:
            self._models.move_to_end(key)
            self.stats.hits += 1
            return cached, True
        self._count_build(model.stats.build_seconds)
        self._models[key] = model
        self._evict()
        return model, False

    def clear(self) -> None:
        self._models.clear()

    def _count_build(self, seconds: float) -> None:
        self.stats.misses += 1
        self.stats.build_seconds += seconds
        self.stats.last_build_seconds = seconds
        self.stats.max_build_seconds = max(self.stats.max_build_seconds, seconds)

    def _evict(self) -> None:
        while len(self._models) > self._capacity:
            self._models.popitem(last=False)
            self.stats.evictions += 1
