"""robust_equilibrium_ros: fast (robust) static-equilibrium tests for legged robots.

The core (this package minus ``ros/``) never imports rclpy. Implements Del Prete,
Tonneau, Mansard, "Fast Algorithms to Test Robust Static Equilibrium for Legged Robots",
ICRA 2016: LP (eq. 5), PP (eq. 6), IP (eq. 7), IPR (eqs. 8-9), QF (eq. 10) and robust
equilibrium (Section V).
"""
from .contacts import ContactSet, rectangle_contact_points, rectangle_contacts
from .methods import (CheckResult, EquilibriumError, EquilibriumModel, available_methods,
                      build_model)
from .methods.direct import build_from_arrays
from .polygon import SupportPolygon

__all__ = ["CheckResult", "ContactSet", "EquilibriumError", "EquilibriumModel",
           "SupportPolygon", "available_methods", "build_from_arrays", "build_model",
           "rectangle_contact_points",
           "rectangle_contacts"]
__version__ = "0.1.0"
