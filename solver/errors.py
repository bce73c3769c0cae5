"""Errors raised by the solver for problems a user can cause.

Messages are one line and name the entity (element, node, joint, file, key) and what is wrong; the
``icada`` command line prints them as ``icada: error: <message>``.
"""

from __future__ import annotations

__all__ = ["DivergenceError", "SolverError"]


class SolverError(ValueError):
    """A solver input is invalid (one-line message naming the entity and the problem)."""


class DivergenceError(SolverError):
    """An iteration (Newton, time step control) failed to converge."""
