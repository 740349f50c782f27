"""``motorlink frc DESIGN --quasi-periodic --parameter P --range A:B``: the design torus on the CLI.

Dispatched from :func:`motorlink.cli.commands.numeric.frc` (the numeric engine does not import
the design glue).
``P`` is ``Omega1`` (crank speed, default) or ``Omega0`` (magnetic frequency) in Hz, or
``e_static`` / ``e_dynamic`` (eccentricity) in µm; the branch is
:func:`motorlink.analysis.design_torus.design_torus_branch`. Output: the summary, or the JSON of
:meth:`DesignTorusBranch.to_dict`; ``--plot`` the line amplitudes at the coupler midpoint.
"""
from __future__ import annotations

from typing import Sequence

from ...analysis.design_torus import TORUS_PARAMETERS, design_torus_branch
from ...design.specs import Design
from ...errors import DesignError

__all__ = ["design_torus_command"]


def _parse_range(text: str | None, parameter: str) -> tuple[float, float]:
    unit = TORUS_PARAMETERS[parameter]
    if not text:
        raise DesignError(f"frc DESIGN --quasi-periodic needs --range A:B ({parameter} in {unit})",
                          hint="e.g. --parameter Omega0 --range 45:55 (Hz) or --parameter e_static --range 0:50 (um)")
    parts = str(text).split(":")
    try:
        a, b = (float(v) for v in parts)
    except ValueError:
        raise DesignError(f"--range {text!r}: must be A:B with two numbers ({parameter} in {unit})") from None
    return a, b


def design_torus_command(design: Design, parameter: str | None, range_: str | None, *,
                         frequencies: str | None = None, harmonics: int | None = None,
                         collocation: str | Sequence[int] | None = None, as_json: bool = False,
                         plot: str | None = None, lines: Sequence[str] | None = None) -> str:
    """The CLI of the design torus (module docstring). ``lines``: the line labels plotted
    (``--coordinate 'Omega0 - Omega1'``; default the four largest Ω0-family lines)."""
    if collocation is not None:
        raise DesignError("--quasi-periodic uses 2-D harmonic balance: give --harmonics H, not --collocation")
    if frequencies not in (None, "", "auto"):
        names = [f.strip() for f in str(frequencies).split(",")]
        if sorted(names) != ["Omega0", "Omega1"]:
            raise DesignError(f"--quasi-periodic {frequencies!r}: a design's torus is in Omega0,Omega1")
    parameter = parameter or "Omega1"
    if parameter not in TORUS_PARAMETERS:
        raise DesignError(f"--parameter {parameter!r}: a design torus continues one of {list(TORUS_PARAMETERS)} "
                          "(Omega1, Omega0 in Hz; e_static, e_dynamic in um)")
    a, b = _parse_range(range_, parameter)
    res = design_torus_branch(design, parameter, (a, b), harmonics=harmonics)
    if lines:
        for lb in lines:
            res.line(str(lb))  # an unknown line is refused before the figure
    if plot:
        res.plot(plot, lines=[str(lb) for lb in lines] if lines else None)
    return res.to_json(indent=2) if as_json else res.summary()
