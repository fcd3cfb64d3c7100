"""Stances written by hand: the YAML files of ``equilibrium_query --stance FILE.yaml``.

A file gives a frame and any mix of single contact points and rectangular soles::

    frame_id: world                 # gravity-aligned, z up (default: world)
    contacts:                       # single points
      - point: [0.30, 0.0, 0.8]     # [m]
        normal: [-1.0, 0.0, 0.0]    # into the robot (default [0, 0, 1]); need not be unit
        tangent: [0.0, 0.0, 1.0]    # optional first tangent t1 (default: the core's rule)
    rectangles:                     # a flat sole = its 4 corner points
      - centre: [0.0, -0.1, 0.0]    # [m]
        size: [0.2, 0.1]            # [m] length along t1, width along n x t1
        yaw: 0.0                    # [rad] heading of t1 about the normal (default 0)
        normal: [0.0, 0.0, 1.0]     # default [0, 0, 1]

config/biped_stance.yaml is an example. Bad content raises ``ValueError`` naming the entry.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ..contacts import ContactSet, default_tangents, rectangle_contacts

UP = (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class StanceSpec:
    """A stance read from a file: (k, 3) points [m], unit normals, tangents, frame."""

    frame_id: str
    points: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray


def _vector(entry: dict, key: str, where: str, size: int = 3, default=None) -> np.ndarray:
    value = entry.get(key, default)
    if value is None:
        raise ValueError(f"{where}: '{key}' is missing")
    array = np.asarray(value, dtype=float).reshape(-1)
    if array.shape != (size,) or not np.isfinite(array).all():
        raise ValueError(f"{where}: '{key}' must be {size} finite numbers, got {value!r}")
    return array


def _unit(vector: np.ndarray, where: str) -> np.ndarray:
    norm = float(np.linalg.norm(vector))
    if norm < 1e-9:
        raise ValueError(f"{where}: zero vector")
    return vector / norm


def sole_rotation(normal, yaw: float) -> np.ndarray:
    """(3, 3) contact frame of a sole: z = the unit normal, x = the heading ``yaw`` [rad]
    (measured in the world xy plane) projected onto the sole's plane."""
    n = _unit(np.asarray(normal, float), "normal")
    heading = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    t1 = heading - heading.dot(n) * n
    if np.linalg.norm(t1) < 1e-6:  # a vertical sole facing the heading: use the core's rule
        t1 = default_tangents(n[None])[0]
    t1 = _unit(t1, "tangent")
    return np.column_stack([t1, np.cross(n, t1), n])


def _contact(entry: dict, where: str):
    point = _vector(entry, "point", where)
    normal = _unit(_vector(entry, "normal", where, default=UP), where + " normal")
    if entry.get("tangent") is None:
        tangent = default_tangents(normal[None])[0]
    else:
        tangent = _vector(entry, "tangent", where)
        tangent = _unit(tangent - tangent.dot(normal) * normal, where + " tangent")
    return point[None], normal[None], tangent[None]


def _rectangle(entry: dict, where: str):
    centre = _vector(entry, "centre", where)
    size = _vector(entry, "size", where, size=2)
    if (size <= 0).any():
        raise ValueError(f"{where}: 'size' must be > 0, got {size.tolist()}")
    rotation = sole_rotation(_vector(entry, "normal", where, default=UP),
                             float(entry.get("yaw", 0.0)))
    return rectangle_contacts(centre, rotation, size / 2)


def parse_stance(document: dict) -> StanceSpec:
    """A :class:`StanceSpec` from the parsed YAML ``document`` (see the module doc)."""
    if not isinstance(document, dict):
        raise ValueError("stance file: expected a mapping with contacts and/or rectangles")
    unknown = set(document) - {"frame_id", "contacts", "rectangles"}
    if unknown:
        raise ValueError(f"stance file: unknown keys {sorted(unknown)}")
    parts = [_contact(entry, f"contacts[{i}]")
             for i, entry in enumerate(document.get("contacts") or [])]
    parts += [_rectangle(entry, f"rectangles[{i}]")
              for i, entry in enumerate(document.get("rectangles") or [])]
    if not parts:
        raise ValueError("stance file: no contacts and no rectangles")
    points, normals, tangents = (np.vstack(column) for column in zip(*parts))
    ContactSet(points, normals, tangents=tangents)  # the core's checks, same messages
    return StanceSpec(str(document.get("frame_id", "world")), points, normals, tangents)


def load_stance(path: str | Path) -> StanceSpec:
    """Read a stance file. Raises ValueError (with the file name) for bad content."""
    try:
        document = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ValueError(f"{path}: {error}") from None
    try:
        return parse_stance(document)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None
