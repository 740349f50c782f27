"""Section 'Modal equations' (Eq. 35-36): the coefficients of the modal model and mode 1 written
out with the design's numbers."""
from __future__ import annotations

import math
from typing import Any

from ..blocks import _figure, _longtable, _stage_box
from ..format import LINE_WIDTH, _fmt, latex_escape, load_template, visible_width

__all__: list[str] = []


def _sec_modal(result: Any) -> str:
    box = _stage_box(result, "modal")
    if box:
        return r"\section{Modal equations}" + "\n" + box
    d = result.design
    modal = result.modal.modal
    text = load_template("modal.tex").substitute(angle=f"{math.degrees(modal.angle):.0f}",
                                                 damping=f"{d.options.damping_ratio:g}",
                                                 damping_kind=latex_escape(d.options.damping_kind),
                                                 count=modal.count)
    amp = modal.F0D_amplitude
    rows = []
    for r in range(modal.count):
        rows.append((str(r + 1), _fmt(modal.frequencies_hz[r]), _fmt(modal.omega[r]), _fmt(modal.xi[r]),
                     _fmt(modal.K01[0][r, r]), _fmt(modal.phiT_M_Ueps[r]), _fmt(modal.Ueps1_phi[r]),
                     _fmt(modal.K0eps[0][r, r]), _fmt(amp[:, r].max()), str(int(amp[:, r].argmax() + 1))))
    text += _longtable("crrrrrrrrr", [r"$r$", r"$f_r$ [Hz]", r"$\omega_r$ [rad/s]", r"$\xi_r$",
                                      r"$(\mathbf K_{011})_{rr}$", r"$\boldsymbol\phi^{\mathrm T}\mathbf M\mathbf U_\varepsilon$",
                                      r"$\mathbf U_{\varepsilon1}^{\mathrm T}\boldsymbol\phi$",
                                      r"$(\mathbf K_{0\varepsilon1})_{rr}$", r"$\max_k|F_{0Dk}|$", r"$k$"], rows,
                       caption="Coefficients of the modal equations (Eq. 36) for this design.", label="tab:modal",
                       size=r"\footnotesize")
    # mode 1 written out with its numbers
    r = 0
    k = int(amp[:, r].argmax())
    w = modal.omega[r]
    kap = modal.K01[0][r, r] + modal.phiT_M_Ueps[r] * modal.Ueps1_phi[r]
    eq = (rf"\ddot\eta_1+{_fmt(2 * modal.xi[r] * w)[1:-1]}\,\dot\eta_1+{_fmt(w * w)[1:-1]}\,\eta_1"
          rf"=\sum_{{k=1}}^{{{amp.shape[0]}}}F_{{0Dk,1}}\cos(k\Omega_1t+\varphi_{{k1}})"
          rf"+\varepsilon\big[{_fmt(-kap)[1:-1]}\,\eta_1+\dots\big]")
    text += ("For mode 1 (only its own terms; $F_{0Dk,1}$ largest at $k=" + str(k + 1) + r"$, $|F_{0D" + str(k + 1)
             + r",1}|=" + _fmt(amp[k, r])[1:-1] + "$):\n")
    text += r"\begin{equation}" + "\n" + (r"\resizebox{0.9\linewidth}{!}{$" + eq + "$}" if visible_width(eq) > LINE_WIDTH
                                         else eq) + r"\tag{cf. 36}" + "\n" + r"\end{equation}" + "\n"
    text += _figure(result, "modal_forcing", r"Harmonics of the modal self-excitation force $|F_{0Dk}|$ (Eq.~32).",
                    "fig:modalforcing", r"0.85\linewidth")
    return text
