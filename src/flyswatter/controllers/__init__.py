"""The two controllers behind one interface (:class:`Controller`).

``seed`` is the report's system as written; ``precise`` keeps its task
structure and makes it exact and limit-respecting.
"""

from flyswatter.controllers.base import MODES, Controller, Plan, make_controller

__all__ = ["MODES", "Controller", "Plan", "make_controller"]
