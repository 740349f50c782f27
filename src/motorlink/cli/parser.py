"""The argument parser of ``motorlink``: every subcommand, its options, their help and defaults.

Parsing only: each subcommand names its handler as ``"MODULE:FUNCTION"`` in
:mod:`motorlink.cli.commands` (``args.handler``), which :func:`motorlink.cli.entry.main` imports
when that command runs. So ``motorlink --help`` or ``motorlink presets`` never import the
heavy engines (CasADi, SymPy, Dask) that other commands need.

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

__all__ = ["build_parser", "CALIBRATION_FREE", "EPILOG"]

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

    def add(name: str, handler: str, help_: str, example: str) -> argparse.ArgumentParser:
        sp = sub.add_parser(
            name, help=help_, description=help_, epilog=f"example:\n  {example}",
            formatter_class=_HelpFormatter,
        )
        sp.set_defaults(handler=handler)
        # --debug also after the command; SUPPRESS keeps a --debug given before it
        sp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show the full traceback on errors (also accepted before the command)")
        return sp

    def add_csv(sp: argparse.ArgumentParser, force: bool = True) -> None:
        sp.add_argument("--csv", metavar="FILE", help=_CSV_HELP)
        if force:
            sp.add_argument("--force", action="store_true", help="replace an existing --csv file")

    design_help = "a preset name (see `motorlink presets`) or a TOML design file"

    sp = add("analyze", "analyze:analyze", "the main job: analyse a design and write a LaTeX derivation report, figures, CSV tables and summary.json",
             "motorlink analyze paper-1links")
    sp.add_argument("design", help=design_help)
    sp.add_argument("--out", help="output folder (default: reports/<design>/)")
    sp.add_argument("--pdf", dest="pdf", action="store_true", default=None, help="compile report.pdf (default: when LaTeX is installed)")
    sp.add_argument("--no-pdf", dest="pdf", action="store_false", help="do not compile the PDF")
    sp.add_argument("--quick", action="store_true", help="a lighter run for a first look (fewer angles and points)")
    sp.add_argument("--force", action="store_true",
                    help="replace an earlier motorlink output in --out (default: write into a fresh sibling folder)")
    sp.add_argument("--figure-formats", metavar="LIST", default=None,
                    help="figure formats, some of pdf,png,svg (default: all three; report.tex includes the PDFs or "
                         "else the PNGs, report.html inlines the SVGs or else the PNGs; fewer draw faster)")

    sp = add("simulate", "numeric:simulate", "time response and spectrum of the coupler midpoint (cf. Figs. 8-13)",
             "motorlink simulate paper-1links --duration 2 --plot response.png")
    sp.add_argument("design", help=design_help)
    sp.add_argument("--duration", type=float, help="simulated time in s (default: 10 crank revolutions)")
    sp.add_argument("--no-motor", action="store_true", help="the linkage without the motor element")
    sp.add_argument("--plot", metavar="FILE", help="write the time response and spectrum figure (format from the "
                    "suffix; default: no figure)")
    sp.add_argument("--json", action="store_true", help="print JSON")
    add_csv(sp)

    sp = add("presets", "design:presets", "list the built-in designs", "motorlink presets --json")
    sp.add_argument("--json", action="store_true", help="print JSON")
    add_csv(sp)

    sp = add("init", "design:init", "write an editable TOML design from a preset",
             "motorlink init my-design.toml --from paper-1links")
    sp.add_argument("file", help="the TOML file to write")
    sp.add_argument("--from", dest="source", default="paper-1links", help="the preset to start from")
    sp.add_argument("--force", action="store_true", help="overwrite an existing file")

    sp = add("material", "design:material", "effective braided-composite properties of each link (Section 2.2)",
             "motorlink material paper-1links --json")
    sp.add_argument("design", help=design_help)
    sp.add_argument("--json", action="store_true", help="print JSON")
    add_csv(sp)

    sp = add("elements", "model:elements", "the symbolic element models of a design (Section 2.1-2.2, Appendix)",
             "motorlink elements paper-1links")
    sp.add_argument("design", help=design_help)
    sp.add_argument("--json", action="store_true", help="print JSON")
    add_csv(sp)

    sp = add("modes", "model:modes", "natural frequencies over the crank cycle (Eq. 35-36)",
             "motorlink modes paper-1links --angles 0:360:30 --count 5 --json")
    sp.add_argument("design", help=design_help)
    sp.add_argument("--angles", default="0:360:30", help="crank angles START:STOP:STEP in degrees (STOP excluded)")
    sp.add_argument("--count", type=int, default=5, help="number of modes")
    sp.add_argument("--no-motor", action="store_true", help="the linkage without the motor element")
    sp.add_argument("--json", action="store_true", help="print JSON")
    sp.add_argument("--plot", metavar="FILE", help="write a figure of the frequencies over the cycle (default: no "
                    "figure)")
    add_csv(sp)

    sp = add("check", "check:check", "resonance conditions of Eq. (37) for a design or given frequencies",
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

    sp = add("mms", "mms:mms", "multiple-scales solvability conditions and response relations",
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
    sp = add("frc", "numeric:frc", "frequency-response curve by pseudo-arclength continuation with stability",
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

    sp = add("backbone", "numeric:backbone", "backbone curve (nonlinear normal mode) by continuation in amplitude",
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

    sp = add("study", "study:study", "a design study: a grid and/or random samples of designs on Dask, results as xarray/Zarr",
             "motorlink study examples/studies/braid_speed_map.toml --workers 2 --out braid-map --plot braid-map/figures")
    _study_arguments(sp)

    sp = add("calibrate", "calibrate:calibrate", "fit uncertain parameters to measured natural frequencies",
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


def _study_arguments(sp: argparse.ArgumentParser) -> None:
    """The options of ``motorlink study`` (:mod:`motorlink.cli.commands.study`)."""
    sp.add_argument("study", help="a study TOML file (docs/studies.md)")
    g = sp.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="worker processes of the local Dask cluster (default: the CPU count; "
                                               "0: no Dask, one point after the other)")
    g.add_argument("--scheduler", metavar="ADDRESS", help="address of a running Dask scheduler, e.g. tcp://host:8786 "
                                                          "(dask-jobqueue, Kubernetes, ...; default: a local "
                                                          "cluster)")
    sp.add_argument("--out", metavar="DIR", help="output folder; results in DIR/results.zarr (default: study-<name>)")
    sp.add_argument("--resume", action="store_true", help="continue an interrupted study in --out (pending points only)")
    sp.add_argument("--plot", metavar="DIR", help="write the figures to DIR (default: no figures)")
    sp.add_argument("--netcdf", metavar="FILE", help="also write the results as NetCDF (must not "
                    "exist; default: not written)")
    sp.add_argument("--batch-size", type=int, help="points per Dask task (default: automatic)")
    sp.add_argument("--no-progress", action="store_true", help="no progress line")
    sp.add_argument("--check", action="store_true", help="validate the study file and print what it would run")
