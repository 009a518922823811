"""One root exception for wristdyn, and the families under it.

Every error raised on purpose by wristdyn is a :class:`WristdynError`. Each subclass
also subclasses the built-in exception a caller would expect (``ValueError``,
``KeyError``, ``RuntimeError``), so ``except ValueError`` keeps working.
Messages name the offending value and, where there is a finite set, the valid choices.
"""

from __future__ import annotations


class WristdynError(Exception):
    """Root of every error that wristdyn raises on purpose."""


class ParameterError(WristdynError, ValueError):
    """A physical parameter is out of its valid range (e.g. a negative stiffness)."""


class UnknownNameError(WristdynError, KeyError):
    """A name (rig, parameter, channel, study) is not among the known ones."""

    def __str__(self) -> str:  # KeyError quotes its argument; keep the message readable
        return str(self.args[0]) if self.args else ""


class URDFError(WristdynError, ValueError):
    """A URDF file is missing, unreadable or describes an invalid rig.

    The message names the file, the element and the problem.
    """


class TraceError(WristdynError, ValueError):
    """A measured or simulated trace is unusable (NaN, gaps, bad time, missing channel)."""


class ConvergenceError(WristdynError, RuntimeError):
    """A solver or a fit did not converge."""


class StabilityError(WristdynError, RuntimeError):
    """A closed loop is unstable for the given gains or parameters."""


class SpecError(WristdynError, ValueError):
    """A study, sweep or controller specification is malformed."""
