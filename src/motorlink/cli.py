"""The ``motorlink`` command line.

Each subcommand is a thin wrapper: it parses arguments, calls one function of the
library that returns text, and prints it. Errors are one clear line and a hint;
``--debug`` shows the traceback.

Subcommands
-----------
analyze     the main job: a full analysis of a design (preset name or TOML file)
simulate    time response and spectrum of the coupler midpoint
presets     list the built-in designs
init        write an editable TOML design from a preset
material    effective braided-composite properties per link
elements    the element models (motor and beam) of a design
modes       natural frequencies over the crank cycle
check       resonance conditions of Eq. (37)
mms         multiple-scales solvability conditions of an oscillator file
frc         frequency-response curve by continuation
backbone    backbone curve by continuation
calibrate   fit uncertain parameters to measured natural frequencies
study       a design study (grid / samples) on Dask, results as xarray/Zarr
"""
from __future__ import annotations

import argparse
import json
import sys
import traceback
import warnings
from typing import Callable, Sequence

__all__ = ["main", "build_parser"]

EPILOG = """examples:
  motorlink analyze paper-1links
  motorlink presets
  motorlink init my-design.toml --from paper-2links
  motorlink material paper-1links --json
  motorlink modes paper-1links --angles 0:360:30 --count 5 --json
  motorlink check paper-1links --json
  motorlink check --frequencies 47,153,269 --omega0 50 --omega1 4.8
  motorlink mms examples/oscillators/duffing_primary.toml
  motorlink frc duffing --parameter Omega --range 0.5:1.6
  motorlink simulate paper-1links --duration 2 --plot response.png
  motorlink study examples/studies/braid_speed_map.toml --workers 2 --plot figures
"""


def _load(design: str):
    from .design import load_design

    return load_design(design)


def _check_csv(args: argparse.Namespace) -> None:
    """Refuse an existing ``--csv`` file (without ``--force``) before any work."""
    if getattr(args, "csv", None):
        from .reports.output_folder import check_new_file

        check_new_file(args.csv, force=args.force, what="--csv file")


def _write_csv(args: argparse.Namespace, rows: list) -> str:
    """Write the command's table to ``--csv`` instead of printing it; returns the line that says so."""
    from .cli_tables import write_csv

    return write_csv(args.csv, rows, force=args.force)


# ---------------------------------------------------------------- subcommands
def _cmd_presets(args: argparse.Namespace) -> str:
    from .design import list_presets

    rows = list_presets()
    if args.csv:
        from .cli_tables import presets_rows

        written = _write_csv(args, presets_rows(rows))
        if not args.json:
            return written
    if args.json:
        return json.dumps([{"name": n, "description": d} for n, d in rows], indent=2)
    width = max(len(n) for n, _ in rows)
    return "\n".join(f"{n:<{width}}  {d}" for n, d in rows)


def _cmd_init(args: argparse.Namespace) -> str:
    from .design import write_preset

    path = write_preset(args.source, args.file, overwrite=args.force)
    return f"wrote {path} (from preset {args.source}); edit it and run: motorlink analyze {path}"


def _cmd_material(args: argparse.Namespace) -> str:
    from .materials import material_report

    _check_csv(args)
    report = material_report(_load(args.design))
    if args.csv:
        from .cli_tables import material_rows

        written = _write_csv(args, material_rows(report))
        if not args.json:
            return written
    if args.json:
        return json.dumps(report, indent=2)
    lines = [f"Effective braided-composite properties of design {report['design']!r}"]
    for link, d in report["links"].items():
        lines.append(
            f"  {link:<8} E_x = {d['axial_modulus_pa'] / 1e9:8.3f} GPa   G_xz = {d['shear_modulus_pa'] / 1e9:7.3f} GPa"
            f"   rho = {d['density_kg_m3']:7.1f} kg/m^3   ({d['micromechanics']}, {d['axial_modulus_rule']})"
        )
    return "\n".join(lines)


def _cmd_elements(args: argparse.Namespace) -> str:
    from .progress import Progress
    from .reports.summary import element_data, element_summary

    _check_csv(args)
    with Progress(2) as bar:
        with bar.stage(f"loading {args.design}"):
            design = _load(args.design)
        with bar.stage("element models (symbolic derivation, cached after the first run)"):
            data = element_data(design)
    if args.csv:
        from .cli_tables import elements_rows

        written = _write_csv(args, elements_rows(data))
        if not args.json:
            return written
    return json.dumps(data, indent=2) if args.json else element_summary(design, data)


def _cmd_analyze(args: argparse.Namespace) -> str:
    from .errors import MotorlinkError
    from .reports.analyze import run_analysis

    result = run_analysis(args.design, args.out, quick=args.quick, pdf=args.pdf, progress=None, force=args.force)
    failed = [s for s in result.stages if not s.ok]
    if failed:  # the report is written either way; the exit status says it is incomplete
        print(result.summary())
        raise MotorlinkError(
            f"{len(failed)} of {len(result.stages)} stages were not computed (first: {failed[0].name}: "
            f"{failed[0].reason})\nhint: the report marks them; run with --debug for the traceback"
        )
    return result.summary()


def _cmd_simulate(args: argparse.Namespace) -> str:
    from .analysis.design_response import simulate_command

    _check_csv(args)
    out = simulate_command(args.design, duration=args.duration, no_motor=args.no_motor, plot=args.plot,
                           as_json=args.json or bool(args.csv))
    if args.csv:  # the labelled spectrum peaks
        from .cli_tables import simulate_rows

        written = _write_csv(args, simulate_rows(json.loads(out)))
        return out if args.json else written
    return out


def _cmd_modes(args: argparse.Namespace) -> str:
    from .model import modes_command

    if args.csv:  # the table from the same sweep as --json
        from .cli_tables import modes_rows

        _check_csv(args)
        out = modes_command(args.design, angles=args.angles, count=args.count, no_motor=args.no_motor, as_json=True,
                            plot=args.plot)
        written = _write_csv(args, modes_rows(json.loads(out)))
        return out if args.json else written
    return modes_command(
        args.design, angles=args.angles, count=args.count, no_motor=args.no_motor, as_json=args.json, plot=args.plot
    )


def _parse_floats(text: str | None, name: str) -> list[float] | None:
    if text is None:
        return None
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        from .errors import DesignError

        raise DesignError(f"{name} = {text!r}: must be a comma-separated list of numbers, e.g. 47,153,269") from None


def _cmd_check(args: argparse.Namespace) -> str:
    from .limits import check_kmax
    from .reports.summary import check_design_command

    if args.kmax is not None:  # before the design's frequency bands are computed
        check_kmax(args.kmax)
    _check_csv(args)
    out = check_design_command(
        args.design,
        frequencies=_parse_floats(args.frequencies, "--frequencies"),
        omega0_hz=args.omega0,
        omega1_hz=args.omega1,
        kmax=args.kmax,
        tolerance=args.tolerance,
        as_json=args.json or bool(args.csv),
        top=None if args.all else args.top,
    )
    if args.csv:  # every condition, ranked (as --json)
        from .cli_tables import check_rows

        written = _write_csv(args, check_rows(json.loads(out)))
        return out if args.json else written
    return out


def _is_design(source: str) -> bool:
    """A preset name or a TOML design file (not an oscillator file, which has [system])."""
    import tomllib
    from pathlib import Path

    from .design import PRESETS

    if source in PRESETS:
        return True
    path = Path(source)
    if path.suffix == ".toml" and path.is_file():
        try:
            data = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError):
            return False
        return "system" not in data and ("motor" in data or "links" in data)
    return False


def _cmd_mms(args: argparse.Namespace) -> str:
    if args.latex:  # refused before the derivation, not after it
        from .reports.output_folder import check_new_file

        check_new_file(args.latex, force=args.force, what="--latex file")
    if _is_design(args.file):
        from pathlib import Path

        from .reports.latex import design_mms_latex
        from .reports.summary import design_mms_analysis

        if args.order not in (None, 1):
            from .errors import DesignError

            raise DesignError(f"--order = {args.order}: the design analysis is first order (use an oscillator file "
                              "for second order)")
        if args.verify or args.hard_excitation is not None:
            from .errors import DesignError

            raise DesignError("--verify and --hard-excitation apply to oscillator files, not to a design")
        from .progress import Progress

        with Progress(3 if args.latex else 2) as bar:
            with bar.stage(f"loading {args.file}"):
                design = _load(args.file)
            with bar.stage("multiple-scales analysis of Eq. (36)" + (f", case {args.case}" if args.case else
                                                                     ", every case the check finds")):
                analysis = design_mms_analysis(design, args.case)
            if args.latex:
                from .reports.output_folder import write_new_file

                with bar.stage(f"LaTeX derivation to {args.latex}"):
                    write_new_file(Path(args.latex), design_mms_latex(analysis), force=args.force,
                                   what="--latex file")
        return analysis.to_json() if args.json else analysis.summary()
    from .perturbation import mms_command

    out = mms_command(args.file, order=args.order, case=args.case, as_json=args.json, latex_path=args.latex,
                      hard_excitation=args.hard_excitation)
    if not args.verify:
        return out
    from .analysis.verify import verify_file

    report = verify_file(args.file, order=args.order, case=args.case, hard_excitation=args.hard_excitation)
    if args.json:
        data = json.loads(out)
        data["verify"] = report.to_dict()
        return json.dumps(data, indent=2)
    return out + "\n" + report.summary()


def _cmd_frc(args: argparse.Namespace) -> str:
    if args.quasi_periodic and _is_design(args.source):
        from .analysis.cli_torus import design_torus_command

        return design_torus_command(_load(args.source), args.parameter, args.range, frequencies=args.quasi_periodic,
                                    harmonics=args.harmonics, collocation=args.collocation, as_json=args.json,
                                    plot=args.plot, lines=args.coordinate)
    if args.quasi_periodic:
        from .numeric.qp_cli import qp_frc_command

        return qp_frc_command(args.source, args.parameter, args.range, frequencies=args.quasi_periodic,
                              harmonics=args.harmonics, collocation=args.collocation, as_json=args.json,
                              plot=args.plot, coordinate=args.coordinate)
    if _is_design(args.source):
        from .analysis.design_response import paper_frequency_response

        if not args.case:
            from .errors import DesignError

            raise DesignError("frc DESIGN needs --case 'k*Omega1 - omega<j>' (a super-harmonic case of the design)",
                              hint="find the cases with `motorlink check DESIGN`, e.g. --case '6*Omega1 - omega1'")
        from .progress import Progress

        with Progress(3 if args.plot else 2) as bar:
            with bar.stage(f"loading {args.source}"):
                design = _load(args.source)
            with bar.stage(f"frequency response of {args.case} by continuation"):
                res = paper_frequency_response(design, args.case, harmonics=args.harmonics)
            if args.plot:
                with bar.stage(f"figure {args.plot}"):
                    res.plot(args.plot)
        return json.dumps(res.to_dict(), indent=2, default=float) if args.json else res.summary()
    from .numeric import frc_command

    if not args.parameter or not args.range:
        from .errors import DesignError

        raise DesignError("frc FILE needs --parameter NAME and --range A:B", hint="e.g. --parameter Omega --range 0.5:1.6")
    return frc_command(
        args.source,
        args.parameter,
        args.range,
        harmonics=args.harmonics,
        collocation=args.collocation,
        as_json=args.json,
        plot=args.plot,
        coordinate=args.coordinate,
    )


def _cmd_backbone(args: argparse.Namespace) -> str:
    from .numeric import backbone_command

    zero = tuple(z for z in (args.zero or "").split(",") if z.strip())
    return backbone_command(  # --mode counts from 1; backbone_command refuses 0
        args.source, amplitude=args.amplitude, mode=args.mode, collocation=args.collocation, as_json=args.json,
        plot=args.plot, zero=zero,
    )


def _cmd_study(args: argparse.Namespace) -> str:
    from .study.cli import study_command

    return study_command(args)


def _cmd_calibrate(args: argparse.Namespace) -> str:
    from .model import calibrate_command

    _check_csv(args)
    out = calibrate_command(
        args.design, _parse_floats(args.target_hz, "--target-hz"), args.free, out=args.out,
        as_json=args.json or bool(args.csv), force=args.force,
    )
    if args.csv:
        from .cli_tables import calibrate_rows

        written = _write_csv(args, calibrate_rows(json.loads(out)))
        return out if args.json else written
    return out


# ---------------------------------------------------------------- parser
class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Raw descriptions and examples; an option's help ends with its default unless the help
    already says it (options without a value, the flags, are off by default)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "default" in text or not action.option_strings or action.default in (None, False, argparse.SUPPRESS):
            return text
        return text + " (default: %(default)s)"


#: The names ``calibrate --free`` accepts, in the order of
#: :data:`motorlink.model.calibration.CALIBRATION_PARAMETERS` (a test keeps them equal; the
#: parser does not import the model for them).
CALIBRATION_FREE = ("fibre_volume_fraction", "modulus_factor", "bending_side", "pin_mass", "crank_root_stiffness")

_CSV_HELP = ("write the table as CSV to FILE instead of printing it (with --json the JSON is still printed); "
             "an existing FILE is refused unless --force (default: print the table)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``motorlink`` with all subcommands."""
    p = argparse.ArgumentParser(
        prog="motorlink",
        description="Nonlinear vibration of a motor-driven four-bar linkage with 3D braided composite links.",
        epilog=EPILOG,
        formatter_class=_HelpFormatter,
    )
    p.add_argument("--debug", action="store_true", help="show the full traceback on errors")
    p.add_argument("--version", action="store_true", help="print the version and exit")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    def add(name: str, func: Callable, help_: str, example: str) -> argparse.ArgumentParser:
        sp = sub.add_parser(
            name, help=help_, description=help_, epilog=f"example:\n  {example}",
            formatter_class=_HelpFormatter,
        )
        sp.set_defaults(func=func)
        # --debug also after the command; SUPPRESS keeps a --debug given before it
        sp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show the full traceback on errors (also accepted before the command)")
        return sp

    def add_csv(sp: argparse.ArgumentParser, force: bool = True) -> None:
        sp.add_argument("--csv", metavar="FILE", help=_CSV_HELP)
        if force:
            sp.add_argument("--force", action="store_true", help="replace an existing --csv file")

    design_help = "a preset name (see `motorlink presets`) or a TOML design file"

    sp = add("analyze", _cmd_analyze, "the main job: analyse a design and write a LaTeX derivation report, figures, CSV tables and summary.json",
             "motorlink analyze paper-1links")
    sp.add_argument("design", help=design_help)
    sp.add_argument("--out", help="output folder (default: reports/<design>/)")
    sp.add_argument("--pdf", dest="pdf", action="store_true", default=None, help="compile report.pdf (default: when LaTeX is installed)")
    sp.add_argument("--no-pdf", dest="pdf", action="store_false", help="do not compile the PDF")
    sp.add_argument("--quick", action="store_true", help="a lighter run for a first look (fewer angles and points)")
    sp.add_argument("--force", action="store_true",
                    help="replace an earlier motorlink output in --out (default: write into a fresh sibling folder)")

    sp = add("simulate", _cmd_simulate, "time response and spectrum of the coupler midpoint (cf. Figs. 8-13)",
             "motorlink simulate paper-1links --duration 2 --plot response.png")
    sp.add_argument("design", help=design_help)
    sp.add_argument("--duration", type=float, help="simulated time in s (default: 10 crank revolutions)")
    sp.add_argument("--no-motor", action="store_true", help="the linkage without the motor element")
    sp.add_argument("--plot", metavar="FILE", help="write the time response and spectrum figure (format from the "
                    "suffix; default: no figure)")
    sp.add_argument("--json", action="store_true", help="print JSON")
    add_csv(sp)

    sp = add("presets", _cmd_presets, "list the built-in designs", "motorlink presets --json")
    sp.add_argument("--json", action="store_true", help="print JSON")
    add_csv(sp)

    sp = add("init", _cmd_init, "write an editable TOML design from a preset",
             "motorlink init my-design.toml --from paper-1links")
    sp.add_argument("file", help="the TOML file to write")
    sp.add_argument("--from", dest="source", default="paper-1links", help="the preset to start from")
    sp.add_argument("--force", action="store_true", help="overwrite an existing file")

    sp = add("material", _cmd_material, "effective braided-composite properties of each link (Section 2.2)",
             "motorlink material paper-1links --json")
    sp.add_argument("design", help=design_help)
    sp.add_argument("--json", action="store_true", help="print JSON")
    add_csv(sp)

    sp = add("elements", _cmd_elements, "the symbolic element models of a design (Section 2.1-2.2, Appendix)",
             "motorlink elements paper-1links")
    sp.add_argument("design", help=design_help)
    sp.add_argument("--json", action="store_true", help="print JSON")
    add_csv(sp)

    sp = add("modes", _cmd_modes, "natural frequencies over the crank cycle (Eq. 35-36)",
             "motorlink modes paper-1links --angles 0:360:30 --count 5 --json")
    sp.add_argument("design", help=design_help)
    sp.add_argument("--angles", default="0:360:30", help="crank angles START:STOP:STEP in degrees (STOP excluded)")
    sp.add_argument("--count", type=int, default=5, help="number of modes")
    sp.add_argument("--no-motor", action="store_true", help="the linkage without the motor element")
    sp.add_argument("--json", action="store_true", help="print JSON")
    sp.add_argument("--plot", metavar="FILE", help="write a figure of the frequencies over the cycle (default: no "
                    "figure)")
    add_csv(sp)

    sp = add("check", _cmd_check, "resonance conditions of Eq. (37) for a design or given frequencies",
             "motorlink check --frequencies 47,153,269 --omega0 50 --omega1 4.8")
    sp.add_argument("design", nargs="?", help=design_help + " (omit with --frequencies)")
    sp.add_argument("--frequencies", help="natural frequencies in Hz, comma-separated (default: the design's, over "
                    "its crank cycle)")
    sp.add_argument("--omega0", type=float, help="magnetic pulsation Omega0 in Hz (default: from the design)")
    sp.add_argument("--omega1", type=float, help="crank speed Omega1 in Hz (default: from the design)")
    sp.add_argument("--kmax", type=int, help="largest harmonic k, p of Omega1 (N of Eq. 31; default: the design's N, 12 "
                    "with --frequencies)")
    sp.add_argument("--tolerance", type=float, default=0.05, help="detuning tolerance |sigma|/omega_r as a "
                    "fraction, not a percentage (0.05 = 5 %%)")
    sp.add_argument("--top", type=int, default=10, help="show the N highest-risk conditions, the rest summarised "
                    "(default: 10)")
    sp.add_argument("--all", action="store_true", help="show every condition, ranked by risk")
    sp.add_argument("--json", action="store_true", help="print JSON")
    add_csv(sp)

    sp = add("mms", _cmd_mms, "multiple-scales solvability conditions and response relations",
             "motorlink mms examples/oscillators/duffing_primary.toml --json\n  motorlink mms paper-1links")
    sp.add_argument("file", help="an oscillator TOML file, or a design (preset or TOML): its Eq. (36) cases")
    sp.add_argument("--order", type=int, choices=(1, 2), help="perturbation order (default: automatic)")
    sp.add_argument("--case", help="the resonance case (default: the file's [resonance]): relations "
                    "'SYMBOL = expression' separated by ';', one symbol on the left (optionally times a number), "
                    "detunings only multiplied by eps, e.g. 'Omega = w0 + eps*sigma', '3*Omega = w0 + eps*sigma', "
                    "'O1 = w0 - O2 + eps*sigma'")
    sp.add_argument("--json", action="store_true", help="print JSON")
    sp.add_argument("--latex", metavar="FILE", help="write the derivation as LaTeX (default: not written)")
    sp.add_argument("--force", action="store_true", help="replace an existing --latex file")
    sp.add_argument("--hard-excitation", choices=("resonance", "excitation"),
                    help="where Lambda = F/(omega^2 - Omega^2) of a hard forcing is evaluated: at the exact "
                         "resonance or at the actual excitation frequency (Nayfeh & Mook; first order); default: "
                         "the file's [resonance] hard_excitation, else resonance")
    sp.add_argument("--verify", action="store_true",
                    help="run the numeric engine (continuation, collocation, Floquet) on every [[evaluate]] at the "
                         "file's eps and print its numbers beside the multiple-scales ones, flagging differences "
                         "above 3*eps**order")

    source_help = "an oscillator TOML file, or a built-in example: duffing, mathieu, parametric_duffing"
    sp = add("frc", _cmd_frc, "frequency-response curve by pseudo-arclength continuation with stability",
             "motorlink frc duffing --parameter Omega --range 0.5:1.6 --collocation 20,4 --plot frc.png\n"
             "  motorlink frc paper-1links --case '6*Omega1 - omega1'")
    sp.add_argument("source", help=source_help + "; or a design (preset or TOML) with --case")
    sp.add_argument("--parameter", help="the continuation parameter (oscillator files; no default, required)")
    sp.add_argument("--range", help="A:B, the parameter range in the parameter's own units (oscillator files; no "
                    "default, required)")
    sp.add_argument("--case", help="a design's resonance case, e.g. '6*Omega1 - omega1' (designs; no default, "
                    "required)")
    sp.add_argument("--quasi-periodic", nargs="?", const="auto", metavar="W0,W1",
                    help="continue the quasi-periodic torus of an oscillator file with two incommensurate "
                         "excitation frequencies W0, W1 (default: the two that multiply t); 2-D harmonic balance. "
                         "For a design (eccentricity, flexible shaft): the (Omega0, Omega1) torus of Eq. (36), "
                         "--parameter Omega1|Omega0 (Hz) or e_static|e_dynamic (um), --coordinate LINE plots lines")
    g = sp.add_mutually_exclusive_group()
    g.add_argument("--harmonics", type=int, help="harmonic balance with H harmonics (default: oscillator files use "
                   "collocation; a design's --case uses harmonic balance with N + 2 harmonics of Omega1)")
    g.add_argument("--collocation", help="collocation N,D (intervals, degree; default: 20,4 for oscillator files)")
    sp.add_argument("--coordinate", nargs="+", metavar="STATE",
                    help="states whose peaks are located (names or indices; several allowed; default: the first)")
    sp.add_argument("--json", action="store_true", help="print JSON")
    sp.add_argument("--plot", metavar="FILE", help="write a figure (default: no figure)")

    sp = add("backbone", _cmd_backbone, "backbone curve (nonlinear normal mode) by continuation in amplitude",
             "motorlink backbone duffing --amplitude 2 --plot backbone.png")
    sp.add_argument("source", help=source_help)
    sp.add_argument("--amplitude", type=float, default=1.0, help="largest amplitude of the backbone, in the units "
                    "of the oscillator file's states")
    sp.add_argument("--mode", type=int, default=1, help="which linear mode to start from, counted from 1 (1 = the "
                    "lowest), as in every command")
    sp.add_argument("--zero", help="parameters set to zero first (damping, forcing), comma-separated (default: none; "
                    "c,F for the built-in duffing)")
    sp.add_argument("--collocation", help="collocation N,D (intervals, degree; default: 20,4)")
    sp.add_argument("--json", action="store_true", help="print JSON")
    sp.add_argument("--plot", metavar="FILE", help="write a figure (default: no figure)")

    sp = add("study", _cmd_study, "a design study: a grid and/or random samples of designs on Dask, results as xarray/Zarr",
             "motorlink study examples/studies/braid_speed_map.toml --workers 2 --out braid-map --plot braid-map/figures")
    from .study.cli import add_arguments as _study_arguments

    _study_arguments(sp)

    sp = add("calibrate", _cmd_calibrate, "fit uncertain parameters to measured natural frequencies",
             "motorlink calibrate paper-1links --target-hz 47,153,269 --free fibre_volume_fraction")
    sp.add_argument("design", help=design_help)
    sp.add_argument("--target-hz", required=True, help="measured frequencies in Hz, comma-separated (no default, "
                    "required)")
    sp.add_argument("--free", nargs="+", required=True, choices=CALIBRATION_FREE, metavar="NAME",
                    help="parameters to fit, one or more of: " + ", ".join(CALIBRATION_FREE)
                    + " (no default, required)")
    sp.add_argument("--out", help="write the calibrated design to this TOML file (default: not written)")
    sp.add_argument("--force", action="store_true", help="replace an existing --out or --csv file")
    sp.add_argument("--json", action="store_true", help="print JSON")
    add_csv(sp, force=False)
    return p


def _user_message(exc: BaseException, args: argparse.Namespace) -> str:
    """The one-line message of an error; files named for decoding and OS errors."""
    if isinstance(exc, UnicodeDecodeError):
        name = next((getattr(args, a) for a in ("file", "source", "design") if getattr(args, a, None)), "the input")
        return (f"{name}: not UTF-8 text ({exc.reason}, byte 0x{exc.object[exc.start]:02x} at position {exc.start}); "
                "save it as UTF-8")
    if isinstance(exc, OSError) and exc.strerror:  # a raw OSError ("[Errno 13] ..."): file and reason
        where = f"{exc.filename}: " if exc.filename else ""
        return f"{where}{exc.strerror.lower()}"
    return str(exc).strip() or type(exc).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``motorlink`` with ``argv``; return the exit status (0 ok, 1 error, 2 usage)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        from . import __version__

        print(__version__)
        return 0
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
        print(f"motorlink {args.command}: warning: {message}", file=sys.stderr)

    try:
        with warnings.catch_warnings():
            if not args.debug:  # one line per warning, as errors; --debug keeps where it came from
                warnings.showwarning = _show_warning
            out = args.func(args)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # one clear line, a hint, no traceback unless --debug
        if args.debug:
            traceback.print_exc()
        else:
            from .errors import MotorlinkError

            kind = "error" if isinstance(exc, (MotorlinkError, ValueError, OSError)) else "internal error"
            msg = _user_message(exc, args)
            print(f"motorlink {args.command}: {kind}: {msg}", file=sys.stderr)
            if "hint:" not in msg:
                print("hint: run with --debug for the full traceback" if kind == "internal error"
                      else f"hint: see `motorlink {args.command} --help`", file=sys.stderr)
        return 1
    if out:
        try:
            print(out)
        except BrokenPipeError:  # e.g. `motorlink modes ... | head`
            sys.stderr.close()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
