"""``motorlink mms FILE | DESIGN``: the multiple-scales solvability conditions (paper Section 3).

* An oscillator file (:mod:`motorlink.equations`): :func:`mms_command` derives the solvability
  conditions of its resonance case (:func:`motorlink.perturbation.mms.solvability_conditions`),
  carries out its ``[[evaluate]]`` requests (:func:`motorlink.perturbation.evaluation.evaluate_request`)
  and prints their summaries or JSON; ``--verify`` adds the numeric cross-check
  (:func:`motorlink.analysis.verify.verify_file`).
* A design: the analysis of its Eq. (36) (:func:`motorlink.analysis.design_mms.design_mms_analysis`),
  every case the check finds or the one ``--case``; ``--latex`` writes its derivation.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from ...analysis.design_mms import design_mms_analysis
from ...analysis.verify import verify_file
from ...equations import load_oscillator_file
from ...errors import DerivationError, DesignError
from ...perturbation.mms import solvability_conditions
from ...perturbation.oscillators import WeaklyNonlinearSystem
from ...perturbation.evaluation import MMSResponse, evaluate_request, standalone_latex
from ...progress import Progress
from ...reports.latex import design_mms_latex
from ...reports.output_folder import check_new_file, write_new_file
from ..common import is_design, load

__all__ = ["mms", "mms_command"]


def mms_command(path: str | Path, *, order: int | None = None, case: str | None = None,
                as_json: bool = False, latex_path: str | Path | None = None,
                hard_excitation: str | None = None) -> str:
    """``motorlink mms FILE [--order 1|2] [--case ...] [--json] [--latex FILE]`` of an oscillator file.

    Derives the solvability conditions of the file's resonance case (or ``case``, relations
    separated by ``;``), carries out its ``[[evaluate]]`` requests and returns the text (or JSON)
    to print; ``latex_path`` also writes the derivation as a LaTeX document. ``hard_excitation``
    (see :func:`~motorlink.perturbation.mms.solvability_conditions`) defaults to the file's
    ``[resonance] hard_excitation``, else ``"resonance"``.
    """
    f = load_oscillator_file(path)
    system = WeaklyNonlinearSystem.from_file(f)
    if hard_excitation is None:
        hard_excitation = str(f.resonance.get("hard_excitation", "resonance"))
    res = solvability_conditions(system, case, order=order, hard_excitation=hard_excitation)
    evals: list[MMSResponse | str] = []
    for i, req in enumerate(f.evaluate):
        try:
            evals.append(evaluate_request(res, req))
        except DesignError as exc:
            raise DesignError(f"{path}: evaluate[{i}]: {exc}") from exc
        except DerivationError as exc:
            # e.g. a frequency response asked of a case without one (another --case): say so
            evals.append(f"evaluate[{i}] ({req.get('what')}): not available for this case: {exc}")
    if latex_path is not None:
        Path(latex_path).write_text(standalone_latex(res.latex(), f"Multiple scales: {Path(path).name}"),
                                    encoding="utf-8")
    if as_json:
        return json.dumps({"file": str(path), "derivation": res.to_dict(),
                           "evaluate": [e.to_jsonable() if isinstance(e, MMSResponse) else {"error": e}
                                        for e in evals]}, indent=2)
    parts = [res.summary()]
    for e in evals:
        parts.append(e.summary() if isinstance(e, MMSResponse) else e)
    if latex_path is not None:
        parts.append(f"wrote {latex_path}")
    return "\n".join(parts)


def _mms_design(args: argparse.Namespace) -> str:
    """``mms DESIGN [--case REL] [--latex FILE] [--json]``: first order, the design's Eq. (36)."""
    if args.order not in (None, 1):
        raise DesignError(f"--order = {args.order}: the design analysis is first order (use an oscillator file "
                          "for second order)")
    if args.verify or args.hard_excitation is not None:
        raise DesignError("--verify and --hard-excitation apply to oscillator files, not to a design")
    with Progress(3 if args.latex else 2) as bar:
        with bar.stage(f"loading {args.file}"):
            design = load(args.file)
        with bar.stage("multiple-scales analysis of Eq. (36)" + (f", case {args.case}" if args.case else
                                                                 ", every case the check finds")):
            analysis = design_mms_analysis(design, args.case)
        if args.latex:
            with bar.stage(f"LaTeX derivation to {args.latex}"):
                write_new_file(Path(args.latex), design_mms_latex(analysis), force=args.force, what="--latex file")
    return analysis.to_json() if args.json else analysis.summary()


def mms(args: argparse.Namespace) -> str:
    """``motorlink mms FILE | DESIGN`` (module docstring)."""
    if args.latex:  # refused before the derivation, not after it
        check_new_file(args.latex, force=args.force, what="--latex file")
    if is_design(args.file):
        return _mms_design(args)
    out = mms_command(args.file, order=args.order, case=args.case, as_json=args.json, latex_path=args.latex,
                      hard_excitation=args.hard_excitation)
    if not args.verify:
        return out
    report = verify_file(args.file, order=args.order, case=args.case, hard_excitation=args.hard_excitation)
    if args.json:
        data: dict[str, Any] = json.loads(out)
        data["verify"] = report.to_dict()
        return json.dumps(data, indent=2)
    return out + "\n" + report.summary()
