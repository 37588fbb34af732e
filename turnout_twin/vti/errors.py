"""Errors raised by the vehicle-track interaction engine."""

from __future__ import annotations


class VTIError(Exception):
    """Base class of the VTI engine's errors (bad model input, failed solve)."""


class ModelError(VTIError):
    """A track or vehicle description the engine cannot use (names the field)."""


class SolverError(VTIError):
    """A solve that did not converge or hit a singular matrix."""
