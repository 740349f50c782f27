"""Exception types of motorlink.

Every error subclasses a builtin so that ``except ValueError`` (bad input) or
``except RuntimeError`` (a solver that failed) keeps working in user code.
"""
from __future__ import annotations

__all__ = [
    "MotorlinkError",
    "DesignError",
    "OutputError",
    "UnitError",
    "AssemblyError",
    "DerivationError",
    "ConvergenceError",
    "UnsupportedTermError",
    "NonFiniteError",
]


class MotorlinkError(Exception):
    """Base class of all motorlink errors."""


class DesignError(MotorlinkError, ValueError):
    """A design (or option set) is invalid.

    ``problems`` lists every problem found, each a string that names the field,
    the value and the allowed range, so that a user can fix them all at once.
    """

    def __init__(self, problems: list[str] | str, *, hint: str | None = None) -> None:
        if isinstance(problems, str):
            problems = [problems]
        self.problems: list[str] = list(problems)
        self.hint = hint
        head = (
            self.problems[0]
            if len(self.problems) == 1
            else f"{len(self.problems)} problems in the design:\n  - " + "\n  - ".join(self.problems)
        )
        super().__init__(head + (f"\nhint: {hint}" if hint else ""))


class UnitError(DesignError):
    """A quantity was written with a missing, unknown or wrong-dimension unit."""


class AssemblyError(DesignError):
    """A four-bar linkage cannot be assembled, or its crank cannot turn fully."""


class DerivationError(MotorlinkError, RuntimeError):
    """A symbolic derivation failed or produced an inconsistent result."""


class OutputError(MotorlinkError, OSError):
    """An output folder or file cannot be written as asked (it holds the user's files, exists
    without ``--force``, is locked by another run, is read-only ...); the message says which."""


class UnsupportedTermError(MotorlinkError, ValueError):
    """A term of an equation cannot be treated by the perturbation engine.

    Raised instead of silently dropping the term; the message names it.
    """


class ConvergenceError(MotorlinkError, RuntimeError):
    """A numerical solver did not converge.

    Attributes
    ----------
    reason : str
        Why it failed (no convergence, singular Jacobian, step below minimum ...).
    parameter : float or None
        The continuation-parameter value at which it failed, when there is one.
    residual : float or None
        The last residual norm.
    partial : object or None
        What had already been computed (e.g. the branch so far); never discarded.
    """

    def __init__(
        self,
        message: str,
        *,
        reason: str = "",
        parameter: float | None = None,
        residual: float | None = None,
        partial: object | None = None,
        hint: str | None = None,
    ) -> None:
        self.reason = reason
        self.parameter = parameter
        self.residual = residual
        self.partial = partial
        self.hint = hint
        super().__init__(message + (f"\nhint: {hint}" if hint else ""))


class NonFiniteError(ConvergenceError):
    """The residual or the Jacobian of a numeric problem is not finite (inf or NaN).

    Attributes
    ----------
    state : str
        The state whose equation gave the non-finite value.
    time : float or None
        Where on the orbit (time of the sample).
    term : str
        The offending term of the equation, when the equations are known symbolically.
    """

    def __init__(self, message: str, *, state: str = "", time: float | None = None, term: str = "",
                 hint: str | None = None) -> None:
        super().__init__(message, reason="non-finite residual or Jacobian", hint=hint)
        self.state = state
        self.time = time
        self.term = term
