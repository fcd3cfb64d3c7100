"""CoM trajectories written by hand: the YAML files of ``equilibrium_query --trajectory``.

A file lists points, each a CoM and (optionally) its acceleration::

    frame_id: world                   # optional (default: the stance's frame)
    points:
      - com: [0.05, 0.0, 0.9]         # [m]
      - com: [0.10, 0.0, 0.9]
        acc: [1.0, 0.0, 0.0]          # [m/s^2] (default [0, 0, 0]: static)

Bad content raises ``ValueError`` naming the entry.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml


@dataclass(frozen=True)
class TrajectorySpec:
    """(n, 3) CoMs [m] and accelerations [m/s^2]; frame_id None = the stance's."""

    frame_id: str | None
    coms: np.ndarray
    accelerations: np.ndarray


def _triple(entry: dict, key: str, where: str, default=None) -> np.ndarray:
    value = entry.get(key, default)
    if value is None:
        raise ValueError(f"{where}: needs {key}: [x, y, z]")
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{where}.{key}: not a list of numbers: {value!r}") from None
    if array.shape != (3,) or not np.isfinite(array).all():
        raise ValueError(f"{where}.{key}: expected 3 finite numbers, got {value!r}")
    return array


def parse_trajectory(document) -> TrajectorySpec:
    if not isinstance(document, dict) or not isinstance(document.get("points"), list):
        raise ValueError("trajectory file: expected a mapping with a list 'points'")
    if not document["points"]:
        raise ValueError("trajectory file: 'points' is empty")
    coms, accelerations = [], []
    for i, entry in enumerate(document["points"]):
        where = f"points[{i}]"
        if not isinstance(entry, dict):
            raise ValueError(f"{where}: expected a mapping with com (and acc)")
        coms.append(_triple(entry, "com", where))
        accelerations.append(_triple(entry, "acc", where, default=(0.0, 0.0, 0.0)))
    frame = document.get("frame_id")
    return TrajectorySpec(None if frame is None else str(frame), np.array(coms),
                          np.array(accelerations))


def load_trajectory(path: str | Path) -> TrajectorySpec:
    """Read a trajectory file. Raises ValueError (with the file name) for bad content."""
    try:
        document = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ValueError(f"{path}: {error}") from None
    try:
        return parse_trajectory(document)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None
