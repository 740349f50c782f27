"""The main job: ``motorlink analyze`` — a full analysis of a design (issue 5).

Runs every stage of the pipeline on one design and writes what it found:

1. effective braided-composite properties (Section 2.2, Eq. 9-14);
2. the symbolic element models (Eq. 1-16, Appendix) and their numbers for the design;
3. the natural frequencies over the crank cycle with and without the motor element
   (Eq. 17-20, 35; NOTES.md item 18) and the modal equations (Eq. 36);
4. the resonance check of Eq. (37) over the cycle, with the multiple resonances;
5. the multiple-scales solvability conditions of the main cases (the paper's cases and
   those the check finds);
6. the frequency-response and backbone curves of the main cases: multiple scales beside
   collocation continuation where the case is periodic;
7. a time response and spectrum of the coupler midpoint (analogue of Figs. 8-13),
   integrating Eq. (34) with frozen matrices.

Every stage degrades gracefully: if its module is missing or raises, the stage is
recorded as "not computed: <reason>" and the run continues. Outputs (under ``out_dir``):
``report.tex`` (+ ``report.pdf`` when pdflatex is installed), ``figures/*.pdf|png``,
``tables/*.csv`` and ``summary.json``. The report itself is built by
:mod:`motorlink.reports.latex`, which only reads the :class:`AnalysisResult`.
"""
from __future__ import annotations

import json
import math
import re
import time
import traceback
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..progress import Progress
from ..errors import DesignError

__all__ = [
    "PAPER_FREQUENCIES_HZ",
    "PAPER_CASES",
    "StageRecord",
    "ResonanceCaseResult",
    "AnalysisResult",
    "run_analysis",
    "default_output_dir",
]

#: The paper's published natural frequencies [Hz] (Section 4; NOTES.md item 15: 54 Hz for 2-links).
PAPER_FREQUENCIES_HZ: dict[str, tuple[float, float, float]] = {
    "1links": (47.0, 153.0, 269.0),
    "2links": (54.0, 177.0, 313.0),
}

#: The paper's resonance cases (Section 4): relation "factor - omega_j" that is nearly zero.
PAPER_CASES: dict[str, tuple[str, ...]] = {
    "1links": ("10*Omega1 - omega1", "Omega0 - Omega1 - omega1"),
    "2links": ("11*Omega1 - omega1", "Omega0 + Omega1 - omega1"),
}

#: Stage names in run order, with their report titles.
STAGES: tuple[tuple[str, str], ...] = (
    ("material", "effective material properties"),
    ("elements", "element models"),
    ("modes", "natural frequencies over the crank cycle"),
    ("modal", "modal equations (Eq. 36)"),
    ("resonance", "resonance check (Eq. 37)"),
    ("mms", "multiple-scales solvability conditions"),
    ("response", "frequency-response and backbone curves"),
    ("time_response", "time response and spectrum of the coupler midpoint"),
)


@dataclass(frozen=True)
class _Settings:
    """How much to compute (``quick`` trims angles, points and durations)."""

    angle_step_deg: float
    sweep_modes: int
    check_modes: int
    frc_points: int
    extra_cases: int
    time_periods: float
    time_samples_per_period: int
    backbone_numeric: bool

    @classmethod
    def make(cls, quick: bool) -> "_Settings":
        if quick:
            return cls(30.0, 5, 3, 80, 1, 2.0, 250, False)
        return cls(5.0, 5, 3, 300, 4, 10.0, 1000, True)


@dataclass
class StageRecord:
    """What one stage did: ``status`` is ``"ok"`` or ``"not computed"`` (with ``reason``)."""

    name: str
    title: str
    status: str = "not computed"
    seconds: float = 0.0
    reason: str = ""
    details: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def to_dict(self) -> dict[str, Any]:
        d = {"title": self.title, "status": self.status, "seconds": round(self.seconds, 4)}
        if self.reason:
            d["reason"] = self.reason
        return d


@dataclass
class ResonanceCaseResult:
    """One resonance case taken through multiple scales (and continuation).

    Attributes
    ----------
    expression : the relation ``factor - omega_j`` that is nearly zero (e.g. ``"10*Omega1 - omega1"``).
    origin : ``"paper"`` or ``"check"`` (found by the resonance check), or both.
    type : resonance type (:data:`motorlink.perturbation.resonance.RESONANCE_TYPES`).
    modes : the modes of the relation (1-based).
    detuning_hz, relative_detuning : of the condition in our model (NaN when not found by the check).
    relation : the detuning relation handed to the engine, e.g. ``"Omega1 = (eps*sigma + omega1)/10"``.
    harmonics : the harmonics k of the self-excitation force kept in the modal model.
    solvability : :class:`motorlink.perturbation.mms.SolvabilityResult` or None.
    symbols : ``[(name, latex, value, meaning)]`` of the coefficients of the modal model.
    response : MMS steady states ``{"sigma", "amplitude", "stable"}`` (rad/s, modal units) or None.
    backbone : ``{"amplitude", "sigma"}`` from the MMS backbone, or None.
    numeric : the collocation :class:`~motorlink.numeric.results.FrequencyResponse` or None.
    notes : what was not computed and why.
    """

    expression: str
    origin: str
    type: str
    modes: tuple[int, ...]
    detuning_hz: float = float("nan")
    relative_detuning: float = float("nan")
    relation: str = ""
    harmonics: tuple[int, ...] = ()
    solvability: Any = None
    symbols: list = field(default_factory=list)
    response: dict | None = None
    backbone: dict | None = None
    numeric: Any = None
    numeric_backbone: Any = None
    figure: str | None = None
    notes: list = field(default_factory=list)
    coefficients: tuple = ()
    system: Any = None
    response_center: float = 0.0
    paper: Any = None
    frequency_relation: Any = None
    agreement: dict | None = None
    numeric_source: str = ""
    response_source: str = ""
    numeric_pfr: Any = None
    numbers_only: bool = False
    detuning_at_nominal: bool = False

    @property
    def slug(self) -> str:
        return re.sub(r"[^A-Za-z0-9]+", "_", self.expression).strip("_")

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "expression": self.expression,
            "origin": self.origin,
            "type": self.type,
            "modes": list(self.modes),
            "relation": self.relation,
            "harmonics": list(self.harmonics),
            "solvability": self.solvability is not None,
            "autonomous": bool(getattr(self.solvability, "autonomous", False)),
            "order": getattr(self.solvability, "order", None),
        }
        if math.isfinite(self.detuning_hz):
            d["detuning_hz"] = float(self.detuning_hz)
            d["relative_detuning"] = float(self.relative_detuning)
        if self.response is not None and len(self.response["amplitude"]):
            amp = np.asarray(self.response["amplitude"])[:, 0]
            if np.any(np.isfinite(amp)):
                i = int(np.nanargmax(amp))
                d["mms_peak"] = {"sigma_hz": float(self.response["sigma"][i] / (2 * math.pi)),
                                 "amplitude": float(amp[i])}
        if self.agreement:
            d["mms_vs_numeric"] = {k: float(v) for k, v in self.agreement.items()}
        elif self.numeric is not None and len(self.numeric):
            lam, amp = self.numeric.peak()
            d["numeric_peak"] = {"sigma_hz": float((lam - self.response_center) / (2 * math.pi)),
                                 "amplitude": float(amp)}
        if self.paper is not None:
            d["excited"] = bool(self.paper.excited)
            d["holds_at_nominal"] = bool(self.paper.holds_at_nominal)
        if self.response_source:
            d["response_source"] = self.response_source
        if self.numeric_source:
            d["numeric_source"] = self.numeric_source
        if self.notes:
            d["notes"] = list(self.notes)
        return d


@dataclass
class AnalysisResult:
    """Everything one ``motorlink analyze`` run computed and wrote.

    Attributes
    ----------
    design : the Design analysed.   out_dir : where the outputs are.
    quick : whether the light settings were used.
    stages : one :class:`StageRecord` per stage, in order.
    data : the stage results by name (EffectiveMaterial per link, ElementModels, ModeSweeps,
        ModalSystem, ResonanceReport, cases, time response arrays ...).
    figures, tables : written files (figure stems without suffix; CSV paths).
    report_tex, report_pdf : the report (pdf None when not compiled; ``pdf_reason`` says why).
    """

    design: Any
    out_dir: Path
    quick: bool
    stages: list[StageRecord] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)
    figures: dict[str, Path] = field(default_factory=dict)
    tables: dict[str, Path] = field(default_factory=dict)
    report_tex: Path | None = None
    report_pdf: Path | None = None
    report_html: Path | None = None
    pdf_reason: str = ""
    latex_log: str = ""
    seconds: float = 0.0
    headline: dict[str, Any] = field(default_factory=dict)

    def stage(self, name: str) -> StageRecord:
        for s in self.stages:
            if s.name == name:
                return s
        raise KeyError(f"{name!r}: no such stage; stages are {[s.name for s in self.stages]}")

    def ran(self, name: str) -> bool:
        """Whether stage ``name`` ran to the end."""
        try:
            return self.stage(name).ok
        except KeyError:
            return False

    @property
    def paper_key(self) -> str | None:
        return _paper_key(self.design)

    def to_dict(self) -> dict[str, Any]:
        """The content of ``summary.json``."""
        d = dict(self.headline)
        d["stages"] = {s.name: s.to_dict() for s in self.stages}
        d["stages_run"] = [s.name for s in self.stages if s.ok]
        d["stages_not_computed"] = {s.name: s.reason for s in self.stages if not s.ok}
        d["timings_s"] = {s.name: round(s.seconds, 4) for s in self.stages}
        d["timings_s"]["total"] = round(self.seconds, 4)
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

    def to_frame(self):
        """One row per stage (name, title, status, seconds, reason)."""
        import pandas as pd

        return pd.DataFrame([{"stage": s.name, "title": s.title, "status": s.status, "seconds": s.seconds,
                              "reason": s.reason} for s in self.stages])

    def plot(self, path: Any = None):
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


# ----------------------------------------------------------------------------- helpers
def _paper_key(design: Any) -> str | None:
    name = (getattr(design, "name", "") or "").lower().replace("-", "").replace("_", "")
    for key in PAPER_FREQUENCIES_HZ:
        if key in name:
            return key
    return None


def default_output_dir(design: Any) -> Path:
    """``reports/<design name>/`` under the current directory (name made file-safe)."""
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", str(getattr(design, "name", "design"))).strip("._") or "design"
    return Path.cwd() / "reports" / safe


def _stage_done(bar: Progress, rec: StageRecord) -> None:
    bar.done("ok" if rec.ok else f"not computed: {rec.reason}", rec.seconds)


def _short_reason(exc: BaseException) -> str:
    msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    text = f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__
    return text[:300]


def _write_csv(result: AnalysisResult, name: str, frame: Any) -> Path:
    path = result.out_dir / "tables" / f"{name}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    frame.to_csv(path, index=False)
    result.tables[name] = path
    return path


def _save_fig(result: AnalysisResult, name: str, fig: Any) -> Path:
    from .plotting.style import save_figure

    stem = result.out_dir / "figures" / name
    save_figure(fig, stem, formats=("pdf", "png", "svg"))  # svg: inlined in report.html
    result.figures[name] = stem
    return stem


def _as_figure(obj: Any) -> Any:
    """The matplotlib Figure of what a ``.plot()`` returned (a Figure, Axes or (fig, ax))."""
    if isinstance(obj, tuple):
        obj = obj[0]
    if isinstance(obj, np.ndarray):
        obj = obj.ravel()[0]
    return obj.figure if hasattr(obj, "figure") and not hasattr(obj, "savefig") else obj


def _with_motor_option(design: Any, include_motor: bool) -> Any:
    if design.options.include_motor == include_motor:
        return design
    return replace(design, options=replace(design.options, include_motor=include_motor))


# ----------------------------------------------------------------------------- stages
def _stage_material(result: AnalysisResult, st: _Settings) -> str:
    import pandas as pd

    from ..materials import effective_material

    d = result.design
    mats: dict[str, Any] = {}
    rows = []
    seen: dict[Any, str] = {}
    for name, link in d.links.items():
        eff = effective_material(link.material)
        mats[name] = eff
        c = link.material
        rows.append({
            "link": name,
            "E_x_gpa": eff.axial_modulus / 1e9,
            "G_xz_gpa": eff.shear_modulus / 1e9,
            "density_kg_m3": eff.density,
            "braid_angle_alpha_deg": math.degrees(c.braid_angle),
            "braid_angle_beta_deg": math.degrees(c.braid_angle_beta),
            "fibre_volume_fraction": c.fibre_volume_fraction,
            "micromechanics": c.micromechanics,
            "EA_n": eff.axial_modulus * link.area,
            "EI_nm2": eff.axial_modulus * link.second_moment,
            "rhoA_kg_m": eff.density * link.area,
        })
        key = repr(c)
        if key not in seen:
            seen[key] = name
            try:
                fig, _ = eff.plot()
                _save_fig(result, f"material_{name}", fig)
            except Exception as exc:  # noqa: BLE001 - a figure must not stop the stage
                result.data.setdefault("figure_notes", []).append(f"material figure of {name}: {_short_reason(exc)}")
    first = next(iter(mats.values()))
    _write_csv(result, "material", pd.DataFrame(rows))
    stiff = pd.DataFrame(first.stiffness / 1e9, columns=[f"C{j + 1}" for j in range(6)])
    stiff.insert(0, "row", [f"C{i + 1}" for i in range(6)])
    _write_csv(result, "material_stiffness_gpa", stiff)
    result.data["material"] = mats
    result.data["material_rows"] = rows
    result.headline["material"] = {r["link"]: {"E_x_gpa": r["E_x_gpa"], "G_xz_gpa": r["G_xz_gpa"],
                                               "density_kg_m3": r["density_kg_m3"]} for r in rows}
    return ", ".join(f"{r['link']} E_x = {r['E_x_gpa']:.2f} GPa" for r in rows)


def _stage_elements(result: AnalysisResult, st: _Settings) -> str:
    import pandas as pd

    from ..symbolic import element_models

    d = result.design
    em = element_models(eccentricity_order=d.options.eccentricity_order, mmf_pole_pairs=d.motor.mmf_pole_pairs)
    result.data["elements"] = em
    m, sh = d.motor, d.motor.shaft
    nums: dict[str, np.ndarray] = {}
    nums["m1"] = np.array(em.motor.mass(sh.l11, sh.l12, sh.l13, sh.density * sh.area, sh.density * sh.polar_moment,
                                        m.rotor_mass, m.rotor_inertia))
    nums["k1"] = np.array(em.motor.stiffness(sh.l11, sh.l12, sh.l13, sh.youngs_modulus * sh.second_moment,
                                             sh.shear_modulus * sh.polar_moment))
    parts = em.motor.magnetic_stiffness_parts(m.stator_inner_radius, m.core_length, m.permeance, m.sigma,
                                              m.stator_mmf, m.rotor_mmf, m.current_phase)
    for nm, k in zip(("K11", "K12", "K13"), parts):
        nums[nm] = np.array(k)
    rows = []
    for nm in ("m1", "k1", "K11", "K12", "K13"):
        A = nums[nm]
        for i in range(A.shape[0]):
            for j in range(i, A.shape[1]):
                if A[i, j] != 0:
                    rows.append({"matrix": nm, "i": i + 1, "j": j + 1, "value": float(A[i, j])})
    _write_csv(result, "elements_motor", pd.DataFrame(rows))
    mats = result.data.get("material")
    rows = []
    beams = {}
    if mats:
        for link_name, link in d.links.items():
            eff = mats[link_name]
            n_el = getattr(d.mesh, link_name)
            le = link.length / n_el
            mb = em.beam.mass_matrix(le, eff.density * link.area)
            kb = em.beam.stiffness_matrix(le, eff.axial_modulus * link.area, eff.axial_modulus * link.second_moment)
            beams[link_name] = (le, mb, kb)
            for nm, A in (("m2", mb), ("k2", kb)):
                for i in range(8):
                    for j in range(i, 8):
                        if A[i, j] != 0:
                            rows.append({"link": link_name, "element_length_m": le, "matrix": nm, "i": i + 1,
                                         "j": j + 1, "value": float(A[i, j])})
        _write_csv(result, "elements_beam", pd.DataFrame(rows))
    result.data["element_numbers"] = nums
    result.data["beam_numbers"] = beams
    return f"{em.source} in {em.seconds:.2f} s"


def _stage_modes(result: AnalysisResult, st: _Settings) -> str:
    import pandas as pd

    from ..model import build_system

    d = result.design
    angles = np.radians(np.arange(0.0, 360.0, st.angle_step_deg))
    systems, sweeps = {}, {}
    for kind, motor in (("with_motor", True), ("without_motor", False)):
        s = build_system(_with_motor_option(d, motor))
        count = min(st.sweep_modes, s.dofmap.n_independent)
        systems[kind] = s
        sweeps[kind] = s.sweep(angles, count)
        _write_csv(result, f"frequencies_{kind}", sweeps[kind].to_frame())
    result.data["systems"] = systems
    result.data["sweeps"] = sweeps
    head = {}
    for kind, sw in sweeps.items():
        f = sw.frequencies_hz
        head[kind] = {f"mode{r + 1}": {"min": float(f[:, r].min()), "max": float(f[:, r].max()),
                                       "at_0_deg": float(f[0, r])} for r in range(sw.count)}
    result.headline["frequencies_hz"] = head
    rm = sweeps["with_motor"].rigid_mode
    if rm is not None:  # the rigid rotation of rotor and mechanism, reported apart (model/rotor.py)
        result.headline["rigid_mode"] = {**rm.to_dict(), "reflected_inertia_fraction":
                                         [float(rm.reflected_inertia_fraction.min()),
                                          float(rm.reflected_inertia_fraction.max())]}
    # figures: both sweeps on one figure, the paper's values as reference lines
    from .plotting.frequencies import plot_frequency_sweep, plot_mode_shape
    from .plotting.style import new_figure

    ref = PAPER_FREQUENCIES_HZ.get(result.paper_key or "")
    fig, axes = new_figure(1, 2, width=7.0, height=3.4, sharey=True)
    for ax, (kind, sw) in zip(axes, sweeps.items()):
        plot_frequency_sweep(sw, None, reference_hz=ref, ax=ax)
        ax.set_title(kind.replace("_", " "))
    _save_fig(result, "frequencies_over_cycle", fig)
    s = systems["with_motor"]
    sw = sweeps["with_motor"]
    fig, axes = new_figure(1, 3, width=7.2, height=2.9)
    for r, ax in enumerate(np.atleast_1d(axes)[: min(3, sw.count)]):
        plot_mode_shape(s, sw.angles[0], sw.shapes[0][:, r], mode=r + 1, frequency_hz=sw.frequencies_hz[0, r], ax=ax)
        ax.set_title(f"mode {r + 1}: {sw.frequencies_hz[0, r]:.1f} Hz\n" + ax.get_title().split(" at ")[-1]
                     if " at " in ax.get_title() else f"mode {r + 1}: {sw.frequencies_hz[0, r]:.1f} Hz")
    _save_fig(result, "mode_shapes", fig)
    # structure of the assembled matrices at crank angle 0 (Eq. 19)
    M, K = s.matrices(0.0, independent=False)
    result.data["assembled"] = (np.asarray(M), np.asarray(K))
    fig, axes = new_figure(1, 2, width=6.0, height=3.0)
    for ax, A, nm in zip(axes, (M, K), ("M", "K + K01 (frozen)")):
        ax.spy(np.abs(np.asarray(A)) > 1e-12 * np.abs(np.asarray(A)).max(), markersize=3, color="#0072B2")
        ax.set_title(f"{nm}: {int(np.count_nonzero(np.abs(np.asarray(A)) > 1e-12 * np.abs(np.asarray(A)).max()))} nonzeros")
        ax.set_xticks(range(0, s.n, 4))
        ax.set_xticklabels([s.dofmap.labels[i] for i in range(0, s.n, 4)], fontsize=6)
        ax.set_yticks(range(0, s.n, 4))
        ax.set_yticklabels([s.dofmap.labels[i] for i in range(0, s.n, 4)], fontsize=6)
        ax.grid(False)
    _save_fig(result, "assembled_structure", fig)
    dof = pd.DataFrame([{"dof": x.label, "kind": x.kind, "link": x.link, "s": x.s, "description": x.description,
                         "independent": i in s.dofmap.independent} for i, x in enumerate(s.dofmap.dofs)])
    _write_csv(result, "dofs", dof)
    return "; ".join(str(sw) for sw in sweeps.values())


def _stage_modal(result: AnalysisResult, st: _Settings) -> str:
    import pandas as pd

    s = result.data["systems"]["with_motor"]
    count = min(st.check_modes, s.dofmap.n_independent)
    modal = s.modal(count, angle=0.0, matrices="frozen")
    result.data["modal"] = modal
    _write_csv(result, "modal", modal.to_frame())
    amp, ph = modal.F0D_amplitude, modal.F0D_phase
    rows = {"k": np.arange(1, amp.shape[0] + 1)}
    for r in range(modal.count):
        rows[f"F0D_mode{r + 1}"] = amp[:, r]
        rows[f"phase_mode{r + 1}_rad"] = ph[:, r]
    _write_csv(result, "modal_forcing", pd.DataFrame(rows))
    from .plotting.style import COLORS, new_figure

    fig, ax = new_figure(height=3.0)
    k = np.arange(1, amp.shape[0] + 1)
    w = 0.8 / modal.count
    for r in range(modal.count):
        ax.bar(k + (r - (modal.count - 1) / 2) * w, amp[:, r], width=w, color=COLORS[r % len(COLORS)],
               label=f"mode {r + 1}")
    ax.set_xlabel(r"harmonic $k$ of the crank speed (frequency $k\Omega_1$)")
    ax.set_ylabel(r"$|F_{0Dk}|$ (modal force)")
    ax.set_yscale("log")
    ax.set_xticks(k)
    ax.legend()
    ax.set_title(f"{result.design.name}: modal self-excitation force, Eq. (32), crank angle 0 at t = 0")
    _save_fig(result, "modal_forcing", fig)
    result.headline["modal"] = {"frequencies_hz": [float(x) for x in modal.frequencies_hz],
                                "damping_ratios": [float(x) for x in modal.xi],
                                "largest_F0D_harmonic": [int(x) for x in amp.argmax(axis=0) + 1]}
    if modal.magnetic_lines:  # the magnetic path (eccentricity / unbalance): its lines at the coupler midpoint
        from ..analysis.magnetic_response import magnetic_line_response

        mag = {"off": magnetic_line_response(result.design)}
        for line in ("Omega0", "Omega0 - Omega1"):
            mag[line] = magnetic_line_response(result.design, tuned_to=(line, 1))
        result.data["magnetic"] = mag
        _write_csv(result, "magnetic_lines", mag["off"].to_frame())
        result.headline["magnetic_lines_um"] = {lb: float(x * 1e6) for lb, x in
                                                zip(mag["off"].labels, mag["off"].amplitudes_m)}
    return f"{modal.count} modes"


def _stage_resonance(result: AnalysisResult, st: _Settings) -> str:
    from ..perturbation.resonance import RESONANCE_TYPES, RISK_DEFINITION, check_resonances

    d = result.design
    sw = result.data["sweeps"]["with_motor"]
    nm = min(st.check_modes, sw.count)
    angles = np.degrees(sw.angles)
    omega0_hz = d.magnetic_frequency / (2 * math.pi)
    omega1_hz = d.operating.crank_speed / (2 * math.pi)
    kmax = d.options.fourier_terms
    from .summary import CHECK_ANGLE_STEP_DEG, design_resonance_report

    # the same check as `motorlink check` (5 deg grid, ranked by risk), whatever the settings
    rep = design_resonance_report(d, kmax=kmax, tolerance=0.05, angle_step_deg=CHECK_ANGLE_STEP_DEG, count=nm)
    result.data["resonance"] = rep
    _write_csv(result, "resonance_conditions", rep.to_frame())
    import pandas as pd

    groups = [{"group": g, "conditions": " & ".join(rep.conditions[i].expression for i in grp)}
              for g, grp in enumerate(rep.multiple)]
    _write_csv(result, "resonance_multiple", pd.DataFrame(groups, columns=["group", "conditions"]))
    # the paper's published frequencies through the same check (fixed frequencies)
    key = result.paper_key
    if key:
        prep = check_resonances(np.array(PAPER_FREQUENCIES_HZ[key]), omega0_hz, omega1_hz, kmax=kmax,
                                tolerance=0.05)
        result.data["resonance_paper"] = prep
        _write_csv(result, "resonance_conditions_paper_frequencies", prep.to_frame())
    try:
        _save_fig(result, "resonance_detunings", _as_figure(rep.plot()))
    except Exception as exc:  # noqa: BLE001
        result.data.setdefault("figure_notes", []).append(f"resonance figure: {_short_reason(exc)}")
    try:
        from ..perturbation.interference import interference_diagram

        rpm = np.linspace(0.25, 2.0, 241) * d.operating.crank_speed * 60 / (2 * math.pi)
        diag = interference_diagram(rep.natural_hz, rpm, omega0_hz=omega0_hz, kmax=kmax,
                                    operating_rpm=d.operating.crank_speed * 60 / (2 * math.pi), forcing=rep.forcing)
        result.data["interference"] = diag
        _save_fig(result, "interference_diagram", _as_figure(diag.plot()))
    except Exception as exc:  # noqa: BLE001
        result.data.setdefault("figure_notes", []).append(f"interference diagram: {_short_reason(exc)}")
    from ..perturbation.frequency_factors import frequency_factors

    ff = frequency_factors(nm, kmax)
    result.data["frequency_factors"] = ff
    mean = sw.frequencies_hz[:, :nm].mean(axis=0)
    rows = []
    for f in ff:
        v = float(np.asarray(f.value(omega0_hz, omega1_hz, mean)))
        rows.append({"expression": f.expression, "family": f.family, "value_hz_at_cycle_mean": v,
                     "sources": "; ".join(f.sources)})
    _write_csv(result, "frequency_factors", pd.DataFrame(rows))
    by_type = {t: len(rep.of_type(t)) for t in RESONANCE_TYPES[:-1] if rep.of_type(t)}
    result.headline["resonance"] = {
        "omega0_hz": omega0_hz, "omega1_hz": omega1_hz, "kmax": kmax, "tolerance": 0.05,
        "angle_step_deg": CHECK_ANGLE_STEP_DEG, "risk_definition": RISK_DEFINITION,
        "count": len(rep.conditions), "by_type": by_type, "multiple_groups": len(rep.multiple),
        "not_excited": sum(1 for c in rep.conditions if not c.excited),
        "ranking": [int(i) for i in rep.ranked()],
        "top": [dict(rep.conditions[i].to_dict(), rank=r + 1) for r, i in enumerate(rep.ranked()[:10])],
        "conditions": [c.to_dict() for c in rep.conditions],
        "multiple": [[int(i) for i in g] for g in rep.multiple],
    }
    if key:
        result.headline["resonance"]["paper_cases"] = {
            e: {"found_in_model": rep.find(e) is not None,
                "found_with_paper_frequencies": result.data["resonance_paper"].find(e) is not None}
            for e in PAPER_CASES[key]}
    return f"{len(rep.conditions)} conditions, {len(rep.multiple)} multiple groups"


# ----------------------------------------------------------------------------- multiple scales
def _main_cases(result: AnalysisResult, st: _Settings) -> list[ResonanceCaseResult]:
    from ..perturbation.resonance import parse_combination

    rep = result.data.get("resonance")
    modal = result.data["modal"]
    n = modal.count
    cases: list[ResonanceCaseResult] = []
    seen: dict[tuple, ResonanceCaseResult] = {}

    def add(expr: str, origin: str, cond: Any = None) -> None:
        from ..perturbation.frequency_factors import canonical_sign

        coeffs = canonical_sign(parse_combination(expr, n)) if cond is None else canonical_sign(cond.relation)
        if coeffs in seen:
            if origin not in seen[coeffs].origin:
                seen[coeffs].origin += f"+{origin}"
            return
        modes = tuple(r + 1 for r in range(n) if coeffs[2 + r])
        if cond is None and rep is not None:
            i = rep.find(expr)
            cond = rep.conditions[i] if i is not None else None
        if cond is not None:
            typ, det, rel = cond.type, cond.detuning_hz, cond.relative_detuning
        else:
            typ, det, rel = _classify_expression(coeffs), float("nan"), float("nan")
        c = ResonanceCaseResult(expr if cond is None else cond.expression, origin, typ, modes, det, rel)
        c.coefficients = tuple(coeffs)
        seen[coeffs] = c
        cases.append(c)

    key = result.paper_key
    if key:
        for e in PAPER_CASES[key]:
            add(e, "paper")
    if rep is not None:
        picked = 0
        for typ in ("super-harmonic", "combination", "primary", "subharmonic-1/2", "subharmonic-1/3", "internal"):
            cands = [c for c in rep.of_type(typ) if len(c.modes) <= 2 and abs(c.relation[1]) <= modal.F0D.shape[0]]
            rank = {id(rep.conditions[i]): r for r, i in enumerate(rep.ranked())}
            cands = [c for c in cands if c.excited]  # by risk; a condition no term excites is not a case
            cands.sort(key=lambda c: rank[id(c)])
            if cands and picked < st.extra_cases:
                add(cands[0].expression, "check", cands[0])
                picked += 1
    return cases


def _classify_expression(coeffs: Sequence[int]) -> str:
    c0, c1, om = coeffs[0], coeffs[1], coeffs[2:]
    nz = sum(1 for x in om if x)
    if c0 == 0 and c1 == 0:
        return "internal"
    if c0 == 0 and nz == 1 and sum(abs(x) for x in om) == 1:
        return "super-harmonic"
    if c1 == 0 and nz == 1 and abs(c0) == 1:
        tot = sum(abs(x) for x in om)
        return {1: "primary", 2: "subharmonic-1/2", 3: "subharmonic-1/3"}.get(tot, "combination")
    return "combination"


def _stage_mms(result: AnalysisResult, st: _Settings) -> str:
    from ..analysis.design_modal import case_relation, symbolic_modal_oscillators
    from ..perturbation.mms import solvability_conditions

    modal = result.data["modal"]
    cases = _main_cases(result, st)
    result.data["cases"] = cases
    done = 0
    for c in cases:
        coeffs = c.coefficients
        k = abs(int(coeffs[1]))
        c.harmonics = (k,) if 1 <= k <= modal.F0D.shape[0] else ()
        try:
            c.relation, _, _ = case_relation(coeffs, modal.count)
            system, c.symbols = symbolic_modal_oscillators(modal, c.modes, c.harmonics)
            c.system = system
            c.solvability = solvability_conditions(system, c.relation)
            done += 1
        except Exception as exc:  # noqa: BLE001 - one case must not stop the others
            c.notes.append(f"solvability conditions not computed: {_short_reason(exc)}")
    extra = _attach_paper_analysis(result, st, cases)
    _analyse_remaining_cases(result, cases)
    result.headline["cases"] = [c.to_dict() for c in cases]
    if not done and not extra:
        raise RuntimeError("no resonance case could be taken through multiple scales: "
                           + "; ".join(n for c in cases for n in c.notes))
    src = result.data.get("paper_analysis_source", "")
    return f"{done}/{len(cases)} cases in closed form" + (f"; {src}" if src else "")


def _attach_paper_analysis(result: AnalysisResult, st: _Settings, cases: list[ResonanceCaseResult]) -> int:
    """Run :func:`motorlink.analysis.design_modal.paper_resonance_analysis` (the design's own
    Eq. 36 with numbers, force scaled to the case's crank speed) and attach each of its cases
    to ours by relation; cases only it has are added. Returns how many it analysed."""
    try:
        from ..analysis.design_modal import paper_resonance_analysis
    except ImportError as exc:
        result.data["paper_analysis_source"] = f"analysis.design_modal not available ({_short_reason(exc)})"
        return 0
    from ..perturbation.frequency_factors import canonical_sign

    modal = result.data["modal"]
    try:
        an = paper_resonance_analysis(result.design, modes=tuple(range(1, modal.count + 1)),
                                      check_angles=max(2, int(round(360 / st.angle_step_deg))),
                                      max_check_cases=st.extra_cases, kmax=result.design.options.fourier_terms)
    except Exception as exc:  # noqa: BLE001
        result.data["paper_analysis_source"] = f"analysis.design_modal failed ({_short_reason(exc)})"
        for c in cases:
            c.notes.append(f"numeric multiple-scales curve of analysis.design_modal not computed: {_short_reason(exc)}")
        return 0
    result.data["paper_analysis"] = an
    result.data["paper_analysis_source"] = "numbers: motorlink.analysis.design_modal"
    try:
        _write_csv(result, "mms_cases", an.to_frame())
    except Exception:  # noqa: BLE001
        pass
    by_vec = {canonical_sign(c.coefficients): c for c in cases if c.coefficients}
    n = modal.count
    for ca_ in an.cases:
        vecs = [tuple(v) + (0,) * (2 + n - len(v)) for v in ca_.case.vectors]
        key = canonical_sign(vecs[0][: 2 + n]) if len(vecs) == 1 else None
        c = by_vec.get(key) if key is not None else None
        if c is None:
            modes = tuple(sorted({m for v in vecs for m in range(1, n + 1) if v[1 + m]}))
            c = ResonanceCaseResult(ca_.case.name.replace(" ≈ 0", ""), ca_.case.source, ca_.case.type, modes)
            c.solvability = ca_.solvability
            c.relation = "; ".join(f"{s_} = {_sstr(e)}" for s_, e in ca_.case.relations)
            c.coefficients = tuple(vecs[0]) if len(vecs) == 1 else ()
            c.numbers_only = True
            cases.append(c)
        c.paper = ca_
        c.frequency_relation = ca_.relation
        if not math.isfinite(c.detuning_hz) and ca_.nominal_detuning:
            j = next((m for m in range(1, n + 1) if vecs[0][1 + m]), 1)
            c.detuning_hz = float(ca_.nominal_detuning[0]) / (2 * math.pi)
            c.relative_detuning = float(ca_.nominal_detuning[0]) / float(modal.omega[j - 1])
            c.detuning_at_nominal = True
        for note in ca_.notes:
            c.notes.append(f"design analysis: {note}")
        if not ca_.excited:
            c.notes.append("design analysis: the case is NOT excited in this model (its coefficients vanish)")
    return len(an.cases)


def _analyse_remaining_cases(result: AnalysisResult, cases: list[ResonanceCaseResult]) -> None:
    """Cases the design's analysis did not cover get their curve from the same Eq. (36) mapping
    (:func:`motorlink.analysis.design_modal.analyse_case`): one mapping for every case."""
    from ..analysis.design_modal import analyse_case, design_case, modal_coefficients

    modal = result.data["modal"]
    coefficients = None
    for c in cases:
        if c.paper is not None or not c.coefficients or c.solvability is None:
            continue
        try:
            if coefficients is None:
                coefficients = modal_coefficients(modal)
            n = modal.count
            v = tuple(c.coefficients) + (0,) * (2 + n - len(c.coefficients))
            c.paper = analyse_case(coefficients, design_case(f"{c.expression} ≈ 0", [v[: 2 + n]], c.origin, c.type))
            c.frequency_relation = c.paper.relation
        except (DesignError, ValueError, ArithmeticError) as exc:
            c.notes.append(f"multiple-scales curve (analysis.design_modal) not computed: {_short_reason(exc)}")


def _sstr(e: Any) -> str:
    import sympy as sp

    return sp.sstr(e)


def _stage_response(result: AnalysisResult, st: _Settings) -> str:
    import pandas as pd

    from .plotting.style import COLORS, MARKERS, STABLE, UNSTABLE, new_figure

    cases = [c for c in result.data.get("cases", []) if c.solvability is not None]
    if not cases:
        raise RuntimeError("no solvability conditions to evaluate")
    done = 0
    for c in cases:
        modal = result.data["modal"]
        r0 = c.modes.index(min(c.modes))
        omega = float(modal.omega[c.modes[r0] - 1])
        c.response_center = omega
        # multiple scales: the design's curve from analysis.design_modal (force at the case's crank speed)
        pc = c.paper
        if pc is not None and pc.curve is not None and len(pc.curve["a"]):
            cv = pc.curve
            o = np.argsort(cv["sigma"])
            c.response = {"sigma": np.asarray(cv["sigma"], float)[o],
                          "amplitude": np.asarray(cv["a"], float)[o][:, None],
                          "stable": np.asarray(cv["stable"], bool)[o],
                          "excitation": np.asarray(cv["excitation"], float)[o]}
            c.response_source = ("analysis.design_modal (F0Dk scaled by (Omega1_case/Omega1)^2 = "
                                 f"{pc.force_scale:.4g})")
        else:
            c.notes.append("MMS frequency response not computed: the design's analysis has no steady-state curve "
                           "for this case" + (f" ({'; '.join(pc.notes)})" if pc is not None and pc.notes else ""))
        # MMS backbone (free oscillation): omega_nl(a) - omega
        if c.frequency_relation is not None and c.response is not None:
            try:
                amax = float(np.nanmax(c.response["amplitude"]))
                a = np.linspace(0.0, 1.2 * amax, 50)
                c.backbone = {"amplitude": a, "sigma": np.asarray(c.frequency_relation.backbone_sigma(a), float),
                              "expression": c.frequency_relation.backbone}
            except Exception as exc:  # noqa: BLE001
                c.notes.append(f"MMS backbone (analysis.design_modal) not computed: {_short_reason(exc)}")
        # numerical continuation where the case is periodic (one excitation frequency)
        if c.type == "super-harmonic" and len(c.modes) == 1 and c.coefficients and c.coefficients[0] == 0:
            done_hb = False
            if pc is not None and pc.excited:
                try:
                    from ..analysis.design_response import paper_frequency_response

                    pfr = paper_frequency_response(result.design, pc.case, modes=tuple(range(1, result.data["modal"].count + 1)))
                    c.numeric = pfr.numeric
                    c.numeric_pfr = pfr
                    c.agreement = dict(pfr.agreement)
                    c.numeric_source = "harmonic balance (analysis.design_response.paper_frequency_response)"
                    done_hb = True
                except Exception as exc:  # noqa: BLE001
                    c.notes.append(f"harmonic-balance continuation not computed: {_short_reason(exc)}")
            if not done_hb:
                c.notes.append("numerical continuation not computed: the case is not excited in the design's "
                               "Eq. (36)" if pc is not None and not pc.excited else
                               "numerical continuation not computed: no design analysis of this case")
        else:
            c.notes.append("numerical continuation not computed: periodic-orbit continuation is run for "
                           "single-mode super-harmonic cases k*Omega1 = omega_r; with Omega0 beside the "
                           "self-excitation harmonics (or several resonant modes) the response is quasi-periodic")
        if c.response is not None:
            amp = np.asarray(c.response["amplitude"])
            if np.all(np.nan_to_num(amp) <= 1e-14 * max(1.0, float(np.nanmax(np.abs(amp))) if amp.size else 1.0)):
                c.notes.append("the steady-state amplitude is zero over the whole detuning range: no term of the "
                               "modal equations of this case excites it in this model (e.g. the magnetic terms "
                               "K012, K013 and the rotor coupling vanish for a mode without rotor transverse motion "
                               "u1, u2); no frequency-response figure")
                c.response = None
                c.backbone = None
        if c.response is None and c.numeric is None:
            continue
        # figure and table
        fig, ax = new_figure(height=3.2)
        rows: dict[str, Any] = {}
        if c.response is not None:
            s_hz = c.response["sigma"] / (2 * math.pi)
            amp = c.response["amplitude"]
            rows["sigma_hz"] = s_hz
            for j, m in enumerate(c.modes):
                rows[f"mms_amplitude_eta{m}"] = amp[:, j]
                a_st = np.where(c.response["stable"], amp[:, j], np.nan)
                a_un = np.where(~c.response["stable"], amp[:, j], np.nan)
                ax.plot(s_hz, a_st, color=COLORS[j], label=f"multiple scales, η{m}", **STABLE)
                ax.plot(s_hz, a_un, color=COLORS[j], **UNSTABLE)
            rows["mms_stable"] = c.response["stable"]
        if c.backbone is not None:
            ax.plot(c.backbone["sigma"] / (2 * math.pi), c.backbone["amplitude"], color="0.3", linestyle=":",
                    linewidth=1.2, label="backbone (multiple scales)")
        if c.numeric is not None and len(c.numeric):
            fr = c.numeric
            pfr = c.numeric_pfr
            if pfr is not None:
                cf = c.coefficients
                base = sum(cf[2 + j] * float(modal.omega[j]) for j in range(min(modal.count, len(cf) - 2)))
                s_num = (cf[1] * np.asarray(pfr.excitation, float) + base) / (2 * math.pi)
                a_num = np.asarray(pfr.numeric_amplitude, float)
                stab = np.asarray(fr.stable, bool)
                label = "harmonic balance"
            else:
                s_num = (fr.parameter - omega) / (2 * math.pi)
                a_num = fr.first_harmonic[:, 0]
                stab = np.asarray(fr.stable, bool)
                label = "collocation"
                for sp_ in fr.special_points:
                    if sp_.kind in MARKERS:
                        ax.plot([(sp_.parameter - omega) / (2 * math.pi)], [sp_.first_harmonic[0]],
                                **MARKERS[sp_.kind])
            ax.plot(s_num, np.where(stab, a_num, np.nan), color=COLORS[1], marker="o", markersize=2.5,
                    linestyle="none", label=f"{label} (stable)")
            if np.any(~stab):
                ax.plot(s_num, np.where(~stab, a_num, np.nan), color=COLORS[1], marker="x", markersize=3,
                        linestyle="none", label=f"{label} (unstable)")
            fr_stable = stab
            _write_csv(result, f"frc_numeric_{c.slug}", pd.DataFrame({"sigma_hz": s_num, "amplitude": a_num,
                                                                      "stable": fr_stable}))
        if c.numeric_backbone is not None and len(c.numeric_backbone):
            bb = c.numeric_backbone
            ax.plot((bb.parameter - omega) / (2 * math.pi), bb.first_harmonic[:, 0], color=COLORS[2],
                    linestyle="-.", linewidth=1.0, label="backbone (collocation)")
        from ..perturbation.resonance import relation_latex
        from .plotting.mms import annotate_frc

        annotate_frc(ax, c, result, relation_latex(c.expression.split(" & ")[0].replace(" ≈ omega", " - omega")))
        if c.response is not None:
            _write_csv(result, f"frc_mms_{c.slug}", pd.DataFrame(rows))
        c.figure = f"frc_{c.slug}"
        _save_fig(result, c.figure, fig)
        done += 1
    result.headline["cases"] = [c.to_dict() for c in result.data.get("cases", [])]
    if not done:
        raise RuntimeError("; ".join(n for c in cases for n in c.notes))
    return f"{done} case(s)"


# ----------------------------------------------------------------------------- time response
def _coupler_midpoint(s: Any, U: np.ndarray, theta0: float) -> tuple[np.ndarray, str]:
    """Transverse deflection of the coupler node at s = 0.5 (start of its second element)."""
    els = [e for e in s.dofmap.elements if e.link == "coupler"]
    mid = min(els, key=lambda e: abs(e.s0 - 0.5))
    ix, iy = mid.dofs[0], mid.dofs[1]
    stt = s.fourbar.solve(np.array([theta0]))
    A, B = np.asarray(stt.A[0]), np.asarray(stt.B[0])
    psi = math.atan2(B[1] - A[1], B[0] - A[0])
    return -math.sin(psi) * U[:, ix] + math.cos(psi) * U[:, iy], f"coupler midpoint (U{ix + 1}, U{iy + 1})"


def _stage_time_response(result: AnalysisResult, st: _Settings) -> str:
    """Eq. (34) with frozen matrices integrated by CVODES; coupler-midpoint deflection and spectrum."""
    import casadi as ca
    import pandas as pd

    s = result.data["systems"]["with_motor"]
    d = result.design
    theta0 = 0.0
    crank_period = 2 * math.pi / d.operating.crank_speed
    t_end = st.time_periods * crank_period
    npts = int(st.time_periods * st.time_samples_per_period)
    spectrum_peaks: list = []
    try:
        from ..analysis.design_response import simulate_design
    except ImportError:
        simulate_design = None
    if simulate_design is not None:
        tr = simulate_design(d, duration=t_end, sample_rate=npts / t_end, angle=theta0)
        result.data["design_time_response"] = tr
        tgrid = np.asarray(tr.t, float)
        w = np.asarray(tr.response, float)
        source = "analysis.design_response.simulate_design (CVODES, full Eq. 34, frozen matrices)"
        try:
            dspec = tr.spectrum(settle=0.5 * float(tgrid[-1] - tgrid[0]), max_hz=None)
            spectrum_peaks = list(dspec.peaks)
        except Exception:  # noqa: BLE001
            spectrum_peaks = []
        label = f"coupler midpoint ({tr.node})"
    else:
        f = s.equations("frozen", angle=theta0)
        n = s.n
        tgrid = np.linspace(0.0, t_end, npts + 1)
        source = "CVODES (report runner; analysis.design_response not available)"
        x = ca.SX.sym("x", 2 * n)
        t = ca.SX.sym("t")
        ode = ca.vertcat(x[n:], f(t, x[:n], x[n:]))
        integ = ca.integrator("eq34", "cvodes", {"x": x, "t": t, "ode": ode}, 0.0, tgrid[1:],
                              {"abstol": 1e-10, "reltol": 1e-8, "max_num_steps": 200000})
        X = np.asarray(integ(x0=np.zeros(2 * n))["xf"])
        U = np.hstack([np.zeros((n, 1)), X[:n]]).T  # (npts+1, n)
        w, label = _coupler_midpoint(s, U, theta0)
    # spectrum of the last half (the start-up transient decays with the modal damping)
    half = len(w) // 2
    seg = w[half:] - w[half:].mean()
    win = np.hanning(seg.size)
    dt = tgrid[1] - tgrid[0]
    spec = np.abs(np.fft.rfft(seg * win)) * 2 / win.sum()
    freq = np.fft.rfftfreq(seg.size, dt)
    result.data["time_response"] = {"t": tgrid, "w": w, "freq": freq, "spectrum": spec, "source": source,
                                    "label": label, "peaks": spectrum_peaks}
    _write_csv(result, "time_response_coupler_midpoint", pd.DataFrame({"t_s": tgrid, "w_m": w}))
    _write_csv(result, "spectrum_coupler_midpoint", pd.DataFrame({"f_hz": freq, "amplitude_m": spec}))
    from .plotting.style import COLORS, new_figure

    if "design_time_response" in result.data:  # the figure of `motorlink simulate --plot`: one implementation
        tr_ = result.data["design_time_response"]
        f3 = max(result.headline.get("modal", {}).get("frequencies_hz", [50.0]))
        fig = tr_.plot(settle=0.5 * float(tgrid[-1] - tgrid[0]), max_hz=float(max(60.0, 1.25 * f3)))
    else:
        fig, axes = new_figure(2, 1, width=6.0, height=5.0)
        axes[0].plot(tgrid, w * 1e3, color=COLORS[0], linewidth=0.9)
        axes[0].set_xlabel("t [s]")
        axes[0].set_ylabel("transverse deflection [mm]")
        axes[0].set_title(f"{d.name}: coupler midpoint, Eq. (34) frozen at crank angle 0 (cf. Figs. 8, 10, 12)")
        fmax = min(freq[-1], 3.5 * max(result.headline.get("modal", {}).get("frequencies_hz", [50.0])))
        sel = freq <= fmax
        axes[1].plot(freq[sel], spec[sel] * 1e3, color=COLORS[0], linewidth=0.9)
        for kk in range(1, d.options.fourier_terms + 1):
            axes[1].axvline(kk * d.operating.crank_speed / (2 * math.pi), color="0.8", linewidth=0.6, zorder=0)
        for fr in result.headline.get("modal", {}).get("frequencies_hz", []):
            axes[1].axvline(fr, color=COLORS[1], linestyle="--", linewidth=0.9)
        for pk in spectrum_peaks[:3]:
            if pk.frequency_hz <= fmax and pk.label:
                axes[1].annotate(pk.label, (pk.frequency_hz, pk.amplitude * 1e3), textcoords="offset points",
                                 xytext=(2, 4), fontsize=6, rotation=60)
        axes[1].set_xlabel("f [Hz]  (grey: kΩ1, dashed: ω_r)")
        axes[1].set_ylabel("amplitude [mm]")
        axes[1].set_title("spectrum of the second half (cf. Figs. 9, 11, 13)")
    _save_fig(result, "time_response_coupler_midpoint", fig)
    i_pk = int(np.argmax(spec[1:]) + 1)
    result.headline["time_response"] = {"t_end_s": float(t_end), "max_abs_deflection_m": float(np.abs(w).max()),
                                        "largest_spectral_peak_hz": float(freq[i_pk]), "integrator": source}
    return f"{t_end:.2f} s, peak at {freq[i_pk]:.1f} Hz"


_STAGE_FUNCS: dict[str, Callable[[AnalysisResult, _Settings], str]] = {
    "material": _stage_material,
    "elements": _stage_elements,
    "modes": _stage_modes,
    "modal": _stage_modal,
    "resonance": _stage_resonance,
    "mms": _stage_mms,
    "response": _stage_response,
    "time_response": _stage_time_response,
}

_NEEDS = {"modal": "modes", "resonance": "modes", "mms": "modal", "response": "mms", "time_response": "modes",
          "elements": None, "modes": None, "material": None}


# ----------------------------------------------------------------------------- entry points
def run_analysis(design: Any, out_dir: str | Path | None = None, *, quick: bool = False, pdf: bool | None = None,
                 progress: bool | None = None, force: bool = False) -> AnalysisResult:
    """Run the whole analysis of ``design`` and write the report, figures, tables and summary.json.

    Parameters
    ----------
    design : a :class:`~motorlink.design.specs.Design`, a preset name or a TOML path.
    out_dir : output folder (default :func:`default_output_dir`, ``reports/<design name>/``).
    quick : fewer crank angles, points and a shorter time response (under a minute).
    pdf : compile ``report.pdf`` (None: when pdflatex is installed; False: never).
    progress : one line per stage with its timing on stderr (None: when stderr is a TTY).
    force : replace an earlier motorlink output in ``out_dir`` (otherwise a fresh sibling
        folder is used, and a warning says which; see :mod:`motorlink.reports.output_folder`).

    Returns
    -------
    AnalysisResult
    """
    from ..design.specs import Design

    if not isinstance(design, Design):
        from ..design import load_design

        design = load_design(str(design))
    if pdf not in (None, True, False):
        raise DesignError(f"pdf = {pdf!r}: must be True, False or None (automatic)")
    out = Path(out_dir) if out_dir is not None else default_output_dir(design)
    from .output_folder import OutputFolder

    with OutputFolder(out, force=force, tool="analyze") as folder:  # staged, renamed into place at the end
        return _run_analysis_in(design, folder, quick=quick, pdf=pdf, progress=progress)


def _run_analysis_in(design: Any, folder: Any, *, quick: bool, pdf: bool | None, progress: bool | None
                     ) -> AnalysisResult:
    out = folder.staging
    (out / "figures").mkdir(exist_ok=True)
    (out / "tables").mkdir(exist_ok=True)
    st = _Settings.make(bool(quick))
    result = AnalysisResult(design=design, out_dir=out, quick=bool(quick))
    result.headline.update({
        "design": design.name,
        "description": getattr(design, "description", ""),
        "quick": bool(quick),
        "settings": {"crank_angle_step_deg": st.angle_step_deg, "modes_checked": st.check_modes,
                     "frc_points": st.frc_points, "time_response_crank_periods": st.time_periods},
    })
    try:
        from .. import __version__

        result.headline["motorlink_version"] = __version__
    except ImportError:  # pragma: no cover
        pass
    key = _paper_key(design)
    if key:
        result.headline["paper_frequencies_hz"] = list(PAPER_FREQUENCIES_HZ[key])
        result.headline["paper_cases"] = list(PAPER_CASES[key])
    bar = Progress(len(STAGES) + 1, enabled=progress)  # every stage on a terminal, with its elapsed time
    t_all = time.perf_counter()
    for name, title in STAGES:
        rec = StageRecord(name, title)
        result.stages.append(rec)
        bar.start(title)
        need = _NEEDS.get(name)
        t0 = time.perf_counter()
        if need and not result.ran(need):
            rec.reason = f"needs the stage '{need}', which was not computed"
        else:
            try:
                rec.details = _STAGE_FUNCS[name](result, st) or ""
                rec.status = "ok"
            except Exception as exc:  # noqa: BLE001 - every stage degrades gracefully
                rec.reason = _short_reason(exc)
                rec.details = traceback.format_exc(limit=6)
        rec.seconds = time.perf_counter() - t0
        _stage_done(bar, rec)
    # the report
    from . import latex as _latex

    bar.start("derivation report (LaTeX)")
    t0 = time.perf_counter()
    result.seconds = time.perf_counter() - t_all
    tex = _latex.write_report(result, out / "report.tex")
    result.report_tex = tex
    from . import html as _html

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
    result.seconds = time.perf_counter() - t_all
    rep_rec = StageRecord("report", "derivation report", "ok", time.perf_counter() - t0,
                          "" if result.report_pdf or not want_pdf else result.pdf_reason)
    _stage_done(bar, rep_rec)
    bar.close()
    result.headline["report_seconds"] = round(rep_rec.seconds, 3)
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
