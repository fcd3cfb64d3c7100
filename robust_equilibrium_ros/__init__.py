"""robust_equilibrium_ros: fast (robust) static-equilibrium tests for legged robots.

The core (this package minus ``ros/``) never imports rclpy. Implements Del Prete,
Tonneau, Mansard, "Fast Algorithms to Test Robust Static Equilibrium for Legged Robots",
ICRA 2016: LP (eq. 5), PP (eq. 6), IP (eq. 7), IPR (eqs. 8-9), QF (eq. 10) and robust
equilibrium (Section V).

The public names below are imported on first use (PEP 562), not with the package: the
console scripts (ros/entry_points.py) import ``robust_equilibrium_ros.ros`` and must
install their signal handlers before numpy and the core load.
"""
from __future__ import annotations

import importlib

#: public name -> the module that defines it
_PUBLIC = {
    "CheckResult": ".methods", "EquilibriumError": ".methods",
    "EquilibriumModel": ".methods", "available_methods": ".methods",
    "build_model": ".methods", "build_from_arrays": ".methods.direct",
    "ContactSet": ".contacts", "rectangle_contact_points": ".contacts",
    "rectangle_contacts": ".contacts", "SupportPolygon": ".polygon",
}
__all__ = sorted(_PUBLIC)
__version__ = "0.1.0"


def __getattr__(name: str):
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value  # the next access is a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
