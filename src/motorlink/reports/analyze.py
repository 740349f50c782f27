"""The main job's writer: ``motorlink analyze`` — a full analysis of a design (issue 5).

:func:`run_analysis` runs the stages of :mod:`motorlink.analysis.main_job` on one design
(material, element models, natural frequencies over the crank cycle, modal equations,
resonance check, multiple scales, frequency responses, time response) and writes what they
hold: ``figures/*.pdf|png|svg`` (drawn by :mod:`motorlink.reports.plotting` through the
results' ``.plot()``), ``tables/*.csv`` (the results' ``.to_frame()``), ``report.tex`` and
``report.html`` (+ ``report.pdf`` when pdflatex is installed) by
:mod:`motorlink.reports.latex`, and ``summary.json``. It never calls a solver. A stage that
failed in a known way is recorded as "not computed: <reason>" and its outputs are left out;
the output folder is staged and renamed into place (:mod:`motorlink.reports.output_folder`).
"""
from __future__ import annotations

import json
import math
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .. import __version__
from ..analysis.main_job import (
    STAGES,
    AnalysisSettings,
    ResonanceCaseResult,
    StageRecord,
    StageStatus,
    run_main_job,
)
from ..analysis.main_job.job import STAGE_FUNCTIONS
from ..design import load_design
from ..design.specs import Design
from ..errors import DesignError
from ..progress import Progress
from . import figure_cache as _figure_cache
from . import html as _html
from . import latex as _latex
from .output_folder import OutputFolder

if TYPE_CHECKING:
    from ..analysis.main_job import (
        ElementsStage,
        MainJobResult,
        MaterialStage,
        MmsStage,
        ModalStage,
        ModesStage,
        ResonanceStage,
        ResponseStage,
        TimeResponseStage,
    )
    from ..design.specs import PaperData

__all__ = [
    "STAGES",
    "StageRecord",
    "StageStatus",
    "ResonanceCaseResult",
    "AnalysisSettings",
    "AnalysisResult",
    "FIGURE_FORMATS",
    "run_analysis",
    "default_output_dir",
]

#: The figure formats written by default: PDF (included by report.tex), PNG (to look at), SVG
#: (inlined in report.html). ``figure_formats`` of :func:`run_analysis` writes fewer.
FIGURE_FORMATS = ("pdf", "png", "svg")

#: The stage functions by name (:data:`motorlink.analysis.main_job.job.STAGE_FUNCTIONS`).
_STAGE_FUNCS = STAGE_FUNCTIONS


@dataclass
class AnalysisResult:
    """Everything one ``motorlink analyze`` run computed and wrote.

    Attributes
    ----------
    job : the :class:`~motorlink.analysis.main_job.MainJobResult` (typed stage results and
        one record per stage); ``design``, ``settings``, ``stages`` and each stage's result
        (``material`` ... ``time_response``) are read from it.
    out_dir : where the outputs are.   quick : whether the light settings were used.
    figures, tables : written files (figure stems without suffix; CSV paths).
    figure_formats : the formats each figure was written in (:data:`FIGURE_FORMATS` by default).
    report_tex, report_pdf, report_html : the report (pdf None when not compiled; ``pdf_reason`` says why).
    seconds : the analysis time before the report.   report_seconds : the writing time.
    """

    job: MainJobResult
    out_dir: Path
    quick: bool
    figures: dict[str, Path] = field(default_factory=dict)
    tables: dict[str, Path] = field(default_factory=dict)
    report_tex: Path | None = None
    report_pdf: Path | None = None
    report_html: Path | None = None
    pdf_reason: str = ""
    latex_log: str = ""
    seconds: float = 0.0
    report_seconds: float = 0.0
    figure_formats: tuple[str, ...] = FIGURE_FORMATS

    # --- the stage results
    @property
    def design(self) -> Design:
        """The design analysed."""
        return self.job.design

    @property
    def settings(self) -> AnalysisSettings:
        """The settings of the run."""
        return self.job.settings

    @property
    def stages(self) -> list[StageRecord]:
        """One :class:`StageRecord` per stage, in order."""
        return list(self.job.records)

    @property
    def paper(self) -> PaperData | None:
        """The paper's published data of the design (its ``[paper]`` table), None for one's own design."""
        return self.job.design.paper

    material = property(lambda self: self.job.material, doc="The material stage (MaterialStage or None).")
    elements = property(lambda self: self.job.elements, doc="The elements stage (ElementsStage or None).")
    modes = property(lambda self: self.job.modes, doc="The modes stage (ModesStage or None).")
    modal = property(lambda self: self.job.modal, doc="The modal stage (ModalStage or None).")
    resonance = property(lambda self: self.job.resonance, doc="The resonance stage (ResonanceStage or None).")
    mms = property(lambda self: self.job.mms, doc="The multiple-scales stage (MmsStage or None).")
    response = property(lambda self: self.job.response, doc="The response stage (ResponseStage or None).")
    time_response = property(lambda self: self.job.time_response, doc="The time response (TimeResponseStage or None).")

    @property
    def cases(self) -> tuple[ResonanceCaseResult, ...]:
        """The resonance cases, with their curves when the response stage ran."""
        return self.job.cases

    def stage(self, name: str) -> StageRecord:
        """The record of stage ``name``."""
        return self.job.stage(name)

    def ran(self, name: str) -> bool:
        """Whether stage ``name`` ran to the end."""
        return self.job.ran(name)

    @property
    def ok(self) -> bool:
        """Whether every stage ran to the end."""
        return self.job.ok

    @property
    def headline(self) -> dict[str, Any]:
        """The headline numbers of ``summary.json`` (without stages, timings and outputs)."""
        d: dict[str, Any] = {"design": self.design.name, "description": self.design.description, "quick": self.quick,
                             "settings": self.settings.to_dict(), "motorlink_version": __version__}
        d.update(self.job.to_dict())
        return d

    def to_dict(self) -> dict[str, Any]:
        """The content of ``summary.json``."""
        d = self.headline
        d["report_seconds"] = round(self.report_seconds, 3)
        d["stages"] = {s.name: s.to_dict() for s in self.stages}
        d["stages_run"] = [s.name for s in self.stages if s.ok]
        d["stages_not_computed"] = {s.name: s.reason for s in self.stages if not s.ok}
        d["timings_s"] = {s.name: round(s.seconds, 4) for s in self.stages}
        d["timings_s"]["total"] = round(self.seconds + self.report_seconds, 4)
        d["outputs"] = {
            "out_dir": str(self.out_dir),
            "report_tex": str(self.report_tex) if self.report_tex else None,
            "report_pdf": str(self.report_pdf) if self.report_pdf else None,
            "report_html": str(self.report_html) if self.report_html else None,
            "pdf_reason": self.pdf_reason or None,
            "figures": sorted(str(p.relative_to(self.out_dir)) for p in self.figures.values()),
            "tables": sorted(str(p.relative_to(self.out_dir)) for p in self.tables.values()),
        }
        return d

    def summary(self) -> str:
        """The short terminal summary of the run."""
        h = self.headline
        lines = [f"motorlink analyze {self.design.name!r}{' (quick)' if self.quick else ''}: "
                 f"{len([s for s in self.stages if s.ok])}/{len(self.stages)} stages in {self.seconds:.1f} s"]
        for s in self.stages:
            mark = "ok " if s.ok else "-- "
            tail = f"{s.seconds:6.2f} s" if s.ok else f"not computed: {s.reason}"
            lines.append(f"  {mark}{s.title:<52} {tail}")
        mat = h.get("material", {})
        if mat:
            lines.append("  E_x: " + ", ".join(f"{k} {v['E_x_gpa']:.2f} GPa" for k, v in mat.items()))
        fr = h.get("frequencies_hz", {})
        for kind in ("with_motor", "without_motor"):
            if kind in fr:
                lines.append(f"  f [Hz] {kind.replace('_', ' ')}: " + ", ".join(
                    f"{m['min']:.1f}-{m['max']:.1f}" for m in fr[kind].values()))
        res = h.get("resonance", {})
        if res:
            lines.append(f"  resonance conditions: {res.get('count', 0)} "
                         f"({', '.join(f'{k} {v}' for k, v in res.get('by_type', {}).items())}), "
                         f"{res.get('count', 0) - res.get('not_excited', 0)} excited by Eq. (36)")
            top = [c for c in res.get("top", []) if c.get("risk")][:3]
            if top:
                lines.append("  highest risk: " + "; ".join(
                    f"{c['expression']} (dwell {100 * c['dwell_fraction']:.0f} %)" for c in top))
        lines.append(f"  outputs in {self.out_dir}/: " + ("report.html, " if self.report_html else "") + "report.tex"
                     + (", report.pdf" if self.report_pdf else f" (no PDF: {self.pdf_reason})")
                     + f", {len(self.figures)} figures, {len(self.tables)} tables, summary.json")
        return "\n".join(lines)

    __str__ = summary

    def to_frame(self) -> pd.DataFrame:
        """One row per stage (name, title, status, seconds, reason)."""
        return self.job.to_frame()

    def plot(self, path: Any = None) -> Any:
        """Stage timings as a bar chart (the stages' own figures are in ``figures``)."""
        from .plotting.style import COLORS, new_figure, save_figure

        fig, ax = new_figure(height=2.8)
        names = [s.name for s in self.stages]
        ax.barh(names, [s.seconds for s in self.stages],
                color=[COLORS[0] if s.ok else "0.7" for s in self.stages])
        ax.invert_yaxis()
        ax.set_xlabel("seconds")
        ax.set_title(f"{self.design.name}: analysis stages (grey: not computed)")
        if path is not None:
            save_figure(fig, path)
        return fig


def default_output_dir(design: Any) -> Path:
    """``reports/<design name>/`` under the current directory (name made file-safe)."""
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", str(getattr(design, "name", "design"))).strip("._") or "design"
    return Path.cwd() / "reports" / safe


# ----------------------------------------------------------------------------- writing files
def _write_csv(result: AnalysisResult, name: str, frame: pd.DataFrame) -> Path:
    path = result.out_dir / "tables" / f"{name}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    frame.to_csv(path, index=False)
    result.tables[name] = path
    return path


def _as_figure(obj: Any) -> Any:
    """The matplotlib Figure of what a ``.plot()`` returned (a Figure, Axes or (fig, ax))."""
    if isinstance(obj, tuple):
        obj = obj[0]
    if isinstance(obj, np.ndarray):
        obj = obj.ravel()[0]
    return obj.figure if hasattr(obj, "figure") and not hasattr(obj, "savefig") else obj


def _save_fig(result: AnalysisResult, name: str, fig: Any) -> Path:
    stem = result.out_dir / "figures" / name
    # pdf: report.tex, svg: inlined in report.html; copied from the figure cache when drawn before
    _figure_cache.save_cached(_as_figure(fig), stem, formats=result.figure_formats)
    result.figures[name] = stem
    return stem


def _write_material(result: AnalysisResult, st: MaterialStage) -> None:
    for link in st.figure_links:
        _save_fig(result, f"material_{link}", st.plot(link))
    _write_csv(result, "material", st.to_frame())
    _write_csv(result, "material_stiffness_gpa", st.stiffness_frame())


def _write_elements(result: AnalysisResult, st: ElementsStage) -> None:
    _write_csv(result, "elements_motor", st.to_frame())
    if st.beam_numbers:
        _write_csv(result, "elements_beam", st.beam_frame())


def _write_modes(result: AnalysisResult, st: ModesStage) -> None:
    for kind in st.sweeps:
        _write_csv(result, f"frequencies_{kind}", st.to_frame(kind))
    paper = result.paper
    _save_fig(result, "frequencies_over_cycle", st.plot(paper.natural_frequencies if paper is not None else None))
    _save_fig(result, "mode_shapes", st.plot_shapes())
    _save_fig(result, "assembled_structure", st.plot_structure())
    _write_csv(result, "dofs", st.dofs_frame())


def _write_modal(result: AnalysisResult, st: ModalStage) -> None:
    _write_csv(result, "modal", st.to_frame())
    _write_csv(result, "modal_forcing", st.forcing_frame())
    _save_fig(result, "modal_forcing", st.plot(result.design.name))
    if st.magnetic:
        _write_csv(result, "magnetic_lines", st.magnetic["off"].to_frame())


def _write_resonance(result: AnalysisResult, st: ResonanceStage) -> None:
    _write_csv(result, "resonance_conditions", st.to_frame())
    _write_csv(result, "resonance_multiple", st.multiple_frame())
    if st.paper_report is not None:
        _write_csv(result, "resonance_conditions_paper_frequencies", st.paper_report.to_frame())
    _save_fig(result, "resonance_detunings", st.plot())
    _save_fig(result, "interference_diagram", st.plot_interference())
    _write_csv(result, "frequency_factors", st.factors_frame())


def _write_mms(result: AnalysisResult, st: MmsStage) -> None:
    if st.analysis is not None:
        _write_csv(result, "mms_cases", st.to_frame())


def _write_response(result: AnalysisResult, st: ResponseStage) -> None:
    for c in st.with_curves:
        if c.numeric is not None and len(c.numeric):
            _write_csv(result, f"frc_numeric_{c.slug}", st.numeric_frame(c))
        if c.response is not None:
            _write_csv(result, f"frc_mms_{c.slug}", st.mms_frame(c))
        _save_fig(result, f"frc_{c.slug}", st.plot(c, design_name=result.design.name))


def _write_time_response(result: AnalysisResult, st: TimeResponseStage) -> None:
    _write_csv(result, "time_response_coupler_midpoint", st.to_frame())
    _write_csv(result, "spectrum_coupler_midpoint", st.spectrum_frame())
    f3 = max(result.modal.modal.frequencies_hz) if result.modal is not None else 50.0
    _save_fig(result, "time_response_coupler_midpoint", st.plot(max_hz=float(max(60.0, 1.25 * f3))))


#: What each stage's result writes (tables and figures), in stage order.
_WRITERS = {"material": _write_material, "elements": _write_elements, "modes": _write_modes,
            "modal": _write_modal, "resonance": _write_resonance, "mms": _write_mms, "response": _write_response,
            "time_response": _write_time_response}


# ----------------------------------------------------------------------------- entry points
def run_analysis(design: Design | str | Path, out_dir: str | Path | None = None, *, quick: bool = False,
                 pdf: bool | None = None, progress: bool | None = None, force: bool = False,
                 settings: AnalysisSettings | None = None,
                 figure_formats: Sequence[str] | str | None = None) -> AnalysisResult:
    """Run the whole analysis of ``design`` and write the report, figures, tables and summary.json.

    Parameters
    ----------
    design : a :class:`~motorlink.design.specs.Design`, a preset name or a TOML path.
    out_dir : output folder (default :func:`default_output_dir`, ``reports/<design name>/``).
    quick : fewer crank angles, points and a shorter time response (``AnalysisSettings.quick()``).
    pdf : compile ``report.pdf`` (None: when pdflatex is installed; False: never).
    progress : one line per stage with its timing on stderr (None: when stderr is a TTY).
    force : replace an earlier motorlink output in ``out_dir`` (otherwise a fresh sibling
        folder is used, and a warning says which; see :mod:`motorlink.reports.output_folder`).
    settings : the :class:`~motorlink.analysis.main_job.AnalysisSettings` (default: the
        quick or the full ones, after ``quick``).
    figure_formats : the formats of the figures, some of ``pdf``, ``png``, ``svg`` (a sequence
        or a comma-separated string; default :data:`FIGURE_FORMATS`, all three). report.tex
        includes the PDFs, or the PNGs when no PDF is written; report.html inlines the SVGs, or
        the PNGs. Fewer formats draw faster (about 0.3-0.5 s of CPU per figure and format).

    Returns
    -------
    AnalysisResult
    """
    if not isinstance(design, Design):
        design = load_design(str(design))
    if pdf not in (None, True, False):
        raise DesignError(f"pdf = {pdf!r}: must be True, False or None (automatic)")
    if settings is not None and not isinstance(settings, AnalysisSettings):
        raise DesignError(f"settings = {settings!r}: must be an AnalysisSettings (or None)")
    formats = _figure_formats(figure_formats)
    st = settings if settings is not None else (AnalysisSettings.quick() if quick else AnalysisSettings())
    out = Path(out_dir) if out_dir is not None else default_output_dir(design)
    with OutputFolder(out, force=force, tool="analyze") as folder:  # staged, renamed into place at the end
        return _run_analysis_in(design, folder, st, quick=st == AnalysisSettings.quick(), pdf=pdf, progress=progress,
                                figure_formats=formats)


def _figure_formats(value: Sequence[str] | str | None) -> tuple[str, ...]:
    """The figure formats asked for, in the order of :data:`FIGURE_FORMATS` (checked)."""
    if value is None:
        return FIGURE_FORMATS
    items = value.split(",") if isinstance(value, str) else list(value)
    asked = {str(v).strip().lower().lstrip(".") for v in items if str(v).strip()}
    bad = sorted(asked - set(FIGURE_FORMATS))
    if bad or not asked:
        raise DesignError(f"figure_formats = {value!r}: {'unknown ' + ', '.join(bad) if bad else 'empty'}; "
                          f"allowed: one or more of {', '.join(FIGURE_FORMATS)}")
    if not asked & {"pdf", "png"}:
        raise DesignError(f"figure_formats = {value!r}: report.tex needs pdf or png figures (LaTeX cannot include SVG)")
    return tuple(f for f in FIGURE_FORMATS if f in asked)


def _run_analysis_in(design: Design, folder: OutputFolder, settings: AnalysisSettings, *, quick: bool,
                     pdf: bool | None, progress: bool | None,
                     figure_formats: tuple[str, ...] = FIGURE_FORMATS) -> AnalysisResult:
    out = folder.staging
    (out / "figures").mkdir(exist_ok=True)
    (out / "tables").mkdir(exist_ok=True)
    bar = Progress(len(STAGES) + 1, enabled=progress)  # every stage on a terminal, with its elapsed time
    job = run_main_job(design, settings, progress=bar)
    result = AnalysisResult(job=job, out_dir=out, quick=quick, seconds=job.seconds, figure_formats=figure_formats)
    bar.start("derivation report (LaTeX)")
    t0 = time.perf_counter()
    for name, _ in STAGES:
        stage_result = getattr(job, name)
        if stage_result is not None:
            _WRITERS[name](result, stage_result)
    tex = _latex.write_report(result, out / "report.tex")
    result.report_tex = tex
    _html.write_html(tex.read_text(encoding="utf-8"), out / "report.html", out)  # readable without TeX
    result.report_html = out / "report.html"
    want_pdf = pdf is not False
    if want_pdf:
        exe = _latex.find_latex()
        if exe is None:
            result.pdf_reason = "pdflatex/lualatex is not installed"
        else:
            pdf_path, log, reason = _latex.compile_pdf(tex, exe)
            result.report_pdf, result.latex_log, result.pdf_reason = pdf_path, log, reason
    else:
        result.pdf_reason = "not requested (--no-pdf)"
    result.report_seconds = time.perf_counter() - t0
    bar.done("ok", result.report_seconds)
    bar.close()
    folder.rebase(result)  # paths as they will be once the staging folder is renamed into place
    with open(out / "summary.json", "w", encoding="utf-8") as fh:
        json.dump(_jsonable(result.to_dict()), fh, indent=2, ensure_ascii=False)
    return result


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    return obj
