"""Section 'Time response and spectrum of the coupler midpoint' (Eq. 34 integrated; cf. Figs. 8-13)."""
from __future__ import annotations

from typing import Any

from ..blocks import _figure, _stage_box
from ..format import latex_escape

__all__: list[str] = []


def _sec_time(result: Any) -> str:
    out = [r"\section{Time response and spectrum of the coupler midpoint}\label{sec:time}"]
    box = _stage_box(result, "time_response")
    if box:
        return out[0] + "\n" + box
    tr = result.time_response
    h = tr.to_dict()
    out.append(r"Eq.~(34) with $\mathbf M$, $\mathbf K$, $\mathbf U_\varepsilon$ frozen at crank angle $0$, the "
               r"self-excitation force as its Fourier series (Eq.~32), the nonlinear rotor coupling (Eq.~28) and "
               r"the magnetic stiffness (Eq.~33), integrated from rest over "
               f"{h['t_end_s']:.2f}\\,s by {latex_escape(tr.source)}. The transverse deflection of the "
               f"{latex_escape(tr.label)} reaches {h['max_abs_deflection_m'] * 1e3:.4g}\\,mm; its spectrum "
               f"(second half of the record) peaks at {h['largest_spectral_peak_hz']:.2f}\\,Hz. "
               r"Compare the paper's Figs.~8--13.")
    out.append(_figure(result, "time_response_coupler_midpoint", "Coupler midpoint: time response and spectrum.",
                       "fig:time", r"0.85\linewidth"))
    return "\n".join(out) + "\n"
