"""Figures of multiple-scales results (:class:`motorlink.perturbation.evaluation.MMSResponse`).

Frequency-response curves from the amplitude-frequency relation (stable branches solid,
unstable dashed, in the one style of :mod:`.style`), the backbone, fold (jump) points and
the peak; fixed points of multi-mode slow flows; transition curves.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ...errors import MotorlinkError
from .style import COLORS, MARKERS, STABLE, UNSTABLE, new_figure, save_figure

__all__ = ["plot_mms_response", "plot_branches", "annotate_frc", "plot_case_response"]


def _segments(x: np.ndarray, y: np.ndarray, stable: np.ndarray):
    """Split a polyline where the stability flag changes (segments share end points)."""
    if x.size == 0:
        return []
    out = []
    start = 0
    for i in range(1, x.size + 1):
        if i == x.size or stable[i] != stable[start]:
            end = min(i + 1, x.size)
            out.append((x[start:end], y[start:end], bool(stable[start])))
            start = i
    return out


def plot_branches(ax, x: np.ndarray, y: np.ndarray, stable: np.ndarray, *, color: str, label: str | None = None,
                  labels: bool = True) -> None:
    """Draw one ordered branch, stable parts solid, unstable parts dashed (``labels=False``:
    no legend entries, for further branches of the same curve)."""
    first_s = first_u = labels
    for xs, ys, st in _segments(np.asarray(x), np.asarray(y), np.asarray(stable, bool)):
        kw = dict(STABLE if st else UNSTABLE)
        lab = None
        if st and first_s:
            lab, first_s = (f"{label} (stable)" if label else "stable"), False
        elif not st and first_u:
            lab, first_u = (f"{label} (unstable)" if label else "unstable"), False
        ax.plot(xs, ys, color=color, label=lab, **kw)


def plot_mms_response(resp: Any, path: str | Path | None = None, *, axis: str = "detuning", ax=None):
    """Plot an :class:`~motorlink.perturbation.evaluation.MMSResponse`.

    Parameters
    ----------
    resp : MMSResponse
    path : file to write (PDF and PNG side by side), optional.
    axis : ``"detuning"`` or ``"excitation"`` (the left side of the resonance relation).
    ax : an existing Axes, optional.

    Returns
    -------
    (fig, ax), or the written paths when ``path`` is given.
    """
    if ax is None:
        fig, ax = new_figure()
    else:
        fig = ax.figure
    res = resp.solvability
    rel = resp.relation
    d = resp.data
    sig_name = str(res.detunings[0]) if res.detunings else "detuning"
    use_exc = axis == "excitation"
    xlabel = sig_name
    if resp.what in ("frequency_response", "peak", "folds") and rel is not None:
        xlabel = _draw_frequency_response(ax, resp, use_exc, xlabel)
    elif resp.what == "steady_states":
        states = d["states"]
        n = len(res.a)
        for r in range(n):
            x = np.array([s.detuning for s in states])
            y = np.array([s.amplitudes[r] for s in states])
            st = np.array([s.stable for s in states])
            ax.plot(x[st], y[st], "o", markersize=2.5, color=COLORS[r % len(COLORS)], label=f"a{r + 1} stable")
            ax.plot(x[~st], y[~st], "x", markersize=3, color=COLORS[r % len(COLORS)], label=f"a{r + 1} unstable")
        ax.set_ylabel("amplitudes")
    elif resp.what == "backbone":
        ax.plot(d["frequency"], d["a"], color=COLORS[2], **STABLE, label="backbone")
        xlabel = "frequency"
        ax.set_ylabel("amplitude")
    elif resp.what == "stability_boundaries":
        vals = [v for v in d["values"] if v]
        for v in vals:
            ax.axvline(v["excitation"] if (use_exc and v["excitation"] is not None) else v["sigma"],
                       color=COLORS[1], **UNSTABLE)
        ax.set_ylabel("")
    ax.set_xlabel(xlabel)
    ax.set_title(f"multiple scales (order {res.order}): {resp.what.replace('_', ' ')}")
    ax.legend(loc="best")
    if path is not None:
        return save_figure(fig, path)
    return fig, ax


def _draw_frequency_response(ax: Any, resp: Any, use_exc: bool, xlabel: str) -> str:
    """The response branches, trivial solution, backbone, folds and peak of an MMS
    frequency response on ``ax``; returns the x label."""
    res, rel, d = resp.solvability, resp.relation, resp.data
    params = resp.request.get("parameters", {})
    grid = d.get("sigma_grid")
    if rel.branches:
        a_top = 1.05 * float(np.max(d["a"])) if np.size(d.get("a", [])) else None
        c = rel.curve(a_max=a_top, parameters=params, points=800)
        keep = np.ones(c["a"].size, bool)
        if grid is not None:  # only the requested detuning range
            keep = (c["sigma"] >= grid.min()) & (c["sigma"] <= grid.max())
        x_all = c["excitation"] if use_exc else c["sigma"]
        for b in np.unique(c["branch"]):
            m = (c["branch"] == b) & keep
            order = np.argsort(c["a"][m])
            plot_branches(ax, x_all[m][order], c["a"][m][order], c["stable"][m][order], color=COLORS[0],
                          label="response", labels=(b == np.unique(c["branch"])[0]))
        have = set(ax.get_legend_handles_labels()[1])
        for st_flag, style in ((True, STABLE), (False, UNSTABLE)):
            lab = f"response ({'stable' if st_flag else 'unstable'})"
            if lab not in have and np.any(c["stable"][keep] == st_flag):
                ax.plot([], [], color=COLORS[0], label=lab, **style)
    else:
        x = d["excitation"] if use_exc else d["sigma"]
        st = d["stable"]
        ax.plot(x[st], d["a"][st], ".", color=COLORS[0], label="stable")
        ax.plot(x[~st], d["a"][~st], "x", color=COLORS[1], label="unstable")
    if rel.trivial and grid is not None:
        xs = grid
        if use_exc:
            from ...perturbation.response import _excitation, _values

            _, exc = _excitation(res, rel.detuning, _values(res, params))
            xs = exc(grid) * np.ones_like(grid) if exc else grid
        ax.plot(xs, np.zeros_like(xs), color=COLORS[3], linewidth=0.8, label="trivial solution")
    _draw_backbone(ax, res, rel, d, params, grid, use_exc)
    folds = d.get("fold_points") or (d.get("folds") if resp.what == "folds" else None)
    if folds:
        ax.plot([p["excitation" if use_exc else "sigma"] for p in folds], [p["a"] for p in folds],
                label="fold (jump)", **MARKERS["fold"])
    pk = d.get("peak") or (d if resp.what == "peak" else None)
    if pk:
        ax.plot([pk["excitation" if use_exc else "sigma"]], [pk["a"]], label="peak", **MARKERS["peak"])
    if use_exc:
        xlabel = str(res.ordered.relations[0][0]) if res.ordered.relations else xlabel
    ax.set_ylabel(f"amplitude {rel.amplitude}")
    return xlabel


def _draw_backbone(ax: Any, res: Any, rel: Any, d: dict, params: dict, grid: Any, use_exc: bool) -> None:
    """The backbone of the relation over the drawn amplitudes (left out when it cannot be
    evaluated there: no peak, or a relation without a real backbone)."""
    try:
        amax = float(np.max(d["a"])) if "a" in d and np.size(d["a"]) else rel.peak(params)["a"]
        ab = np.linspace(0, amax * 1.05, 100)
        sb = rel.backbone_sigma(ab, params)
        if grid is not None:
            inside = (sb >= grid.min()) & (sb <= grid.max())
            ab, sb = ab[inside], sb[inside]
        if use_exc:
            from ...perturbation.response import _excitation, _values

            _, exc = _excitation(res, rel.detuning, _values(res, params))
            sb = exc(sb) * np.ones_like(sb) if exc else sb
        ax.plot(sb, ab, color=COLORS[2], linestyle=":", linewidth=1.2, label="backbone")
    except (MotorlinkError, ValueError, TypeError, KeyError, ArithmeticError):
        return


def annotate_frc(ax: Any, case: Any, relation_tex: str, design_name: str = "") -> None:
    """Labels of a report FR curve: typeset relation, modal amplitude with the coupler-midpoint
    amplitude in mm on a second axis (``case.coupler_mm_per_modal_unit``), and a note when the
    curve is linear (no fold) or the case is not near resonance at the operating speed."""
    mode = case.modes[0] if case.modes else 1
    ax.set_xlabel(f"detuning $\\sigma/2\\pi$ [Hz]   (${relation_tex} = \\varepsilon\\sigma$)")
    ax.set_ylabel(f"modal amplitude $\\eta_{{{mode}}}$ (mass-normalised)")
    mm = case.coupler_mm_per_modal_unit
    if mm is not None:
        sec = ax.secondary_yaxis("right", functions=(lambda a: a * mm, lambda y: y / mm))
        sec.set_ylabel("coupler midpoint, transverse [mm]")
    folds = [p for p in getattr(case.numeric, "special_points", ()) or () if getattr(p, "kind", "") == "fold"]
    unstable = case.response is not None and not bool(np.all(case.response["stable"]))
    linear = not folds and not unstable
    notes = (["not near resonance at the operating speed: curve at the crank speed where it would hold"]
             if case.off_resonance else [])
    notes += ["linear at this forcing: single-valued, no fold"] if linear else []
    ax.set_title((f"{design_name}: " if design_name else "") + f"{case.type} resonance ${relation_tex} \\approx 0$"
                 + "".join("\n" + n for n in notes), fontsize=8.5)
    ax.legend(loc="upper left", fontsize=7)


def plot_case_response(case: Any, modal: Any, path: Any = None, *, design_name: str = "") -> Any:
    """The frequency response of a main-job case (:class:`~motorlink.analysis.main_job.ResonanceCaseResult`):
    multiple scales (stable solid, unstable dashed), its backbone, the numerical points
    (harmonic balance or collocation, with their special points) and the backbone of the
    numerical continuation; detuning from ``case.response_center``."""
    from ...analysis.main_job.response import numeric_curve
    from ...perturbation.resonance import relation_latex

    fig, ax = new_figure(height=3.2)
    omega = case.response_center
    if case.response is not None:
        s_hz = case.response["sigma"] / (2 * np.pi)
        amp = case.response["amplitude"]
        for j, m in enumerate(case.modes):
            ax.plot(s_hz, np.where(case.response["stable"], amp[:, j], np.nan), color=COLORS[j],
                    label=f"multiple scales, η{m}", **STABLE)
            ax.plot(s_hz, np.where(~case.response["stable"], amp[:, j], np.nan), color=COLORS[j], **UNSTABLE)
    if case.backbone is not None:
        ax.plot(case.backbone["sigma"] / (2 * np.pi), case.backbone["amplitude"], color="0.3", linestyle=":",
                linewidth=1.2, label="backbone (multiple scales)")
    if case.numeric is not None and len(case.numeric):
        s_num, a_num, stab, label = numeric_curve(case, modal)
        if case.numeric_pfr is None:
            for sp_ in case.numeric.special_points:
                if sp_.kind in MARKERS:
                    ax.plot([(sp_.parameter - omega) / (2 * np.pi)], [sp_.first_harmonic[0]], **MARKERS[sp_.kind])
        ax.plot(s_num, np.where(stab, a_num, np.nan), color=COLORS[1], marker="o", markersize=2.5,
                linestyle="none", label=f"{label} (stable)")
        if np.any(~stab):
            ax.plot(s_num, np.where(~stab, a_num, np.nan), color=COLORS[1], marker="x", markersize=3,
                    linestyle="none", label=f"{label} (unstable)")
    annotate_frc(ax, case, relation_latex(case.expression.split(" & ")[0].replace(" ≈ omega", " - omega")),
                 design_name)
    if path is not None:
        save_figure(fig, path)
    return fig
