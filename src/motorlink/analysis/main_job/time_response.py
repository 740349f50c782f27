"""Stage 8 of the main job: a time response and spectrum of the coupler midpoint.

Eq. (34) with the matrices frozen at crank angle 0, the self-excitation force as its Fourier
series (Eq. 32), the nonlinear rotor coupling (Eq. 28) and the magnetic stiffness (Eq. 33),
integrated from rest (:func:`motorlink.analysis.design_response.simulate_design`) in the split
modal form by the exponential Runge-Kutta scheme of order 4 (``method="exponential"``: the
linear constant part exact, the step one output interval while the step-doubling error
estimate meets rtol 1e-8; about 10x cheaper than CVODES BDF on the full record and closer to a tight reference,
docs/validation.md);
the transverse deflection of the coupler midpoint and its spectrum over the second half of the
record (the start-up transient decays with the modal damping), the analogue of the paper's
Figs. 8-13. Hands a :class:`TimeResponseStage` on.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from ..design_response import simulate_design, time_method
from .settings import STAGE_ERRORS

if TYPE_CHECKING:
    from ...design.specs import Design
    from ..design_response import DesignTimeResponse, SpectrumPeak
    from .modes import ModesStage
    from .settings import AnalysisSettings

__all__ = ["TimeResponseStage", "time_response_stage"]

#: Where the record comes from (stated in the report), by ``simulate_design``'s ``method``
#: (:func:`~motorlink.analysis.design_response.time_method`: the exponential integrator of the split
#: form, CVODES on the direct form where the design has the air-gap path).
SOURCES = {
    "exponential": ("analysis.design_response.simulate_design (exponential Runge-Kutta order 4, full Eq. 34 in "
                    "the split modal form, frozen matrices)"),
    "cvodes": ("analysis.design_response.simulate_design (CVODES BDF, full Eq. 34 as written: the air-gap path "
               "is outside the split form, frozen matrices)"),
}


@dataclass(frozen=True)
class TimeResponseStage:
    """The coupler-midpoint record and its spectrum.

    Attributes
    ----------
    response : the :class:`~motorlink.analysis.design_response.DesignTimeResponse`.
    t, w : times [s] and transverse deflection of the coupler midpoint [m].
    freq, spectrum : frequencies [Hz] and amplitude [m] of the Hann-windowed second half.
    peaks : the labelled spectral peaks of the design's spectrum (empty when it failed).
    t_end : the record's length [s].  source, label : where it came from, which node.
    """

    response: DesignTimeResponse
    t: np.ndarray
    w: np.ndarray
    freq: np.ndarray
    spectrum: np.ndarray
    peaks: tuple[SpectrumPeak, ...]
    t_end: float
    source: str
    label: str

    @property
    def largest_peak_hz(self) -> float:
        """The frequency of the largest spectral line above 0 Hz."""
        return float(self.freq[int(np.argmax(self.spectrum[1:]) + 1)])

    def to_frame(self) -> pd.DataFrame:
        """``tables/time_response_coupler_midpoint.csv``: t [s], w [m]."""
        return pd.DataFrame({"t_s": self.t, "w_m": self.w})

    def spectrum_frame(self) -> pd.DataFrame:
        """``tables/spectrum_coupler_midpoint.csv``: f [Hz], amplitude [m]."""
        return pd.DataFrame({"f_hz": self.freq, "amplitude_m": self.spectrum})

    def plot(self, max_hz: float = 100.0) -> Any:
        """The record and its spectrum (the figure of ``motorlink simulate --plot``)."""
        return self.response.plot(settle=0.5 * float(self.t[-1] - self.t[0]), max_hz=max_hz)

    def to_dict(self) -> dict[str, Any]:
        """``time_response`` of ``summary.json``."""
        return {"t_end_s": float(self.t_end), "max_abs_deflection_m": float(np.abs(self.w).max()),
                "largest_spectral_peak_hz": self.largest_peak_hz, "integrator": self.source}

    def summary(self) -> str:
        """The record's length and its largest spectral line."""
        return f"{self.t_end:.2f} s, peak at {self.largest_peak_hz:.1f} Hz"


def time_response_stage(design: Design, settings: AnalysisSettings, modes: ModesStage | None = None) -> TimeResponseStage:
    """Integrate Eq. (34) of ``design`` from rest over ``settings.time_periods`` crank periods
    (on the system with the motor that the modes stage built, when ``modes`` is given)."""
    t_end = settings.time_periods * 2 * math.pi / design.operating.crank_speed
    npts = int(settings.time_periods * settings.time_samples_per_period)
    system = modes.systems["with_motor"] if modes is not None else None
    method = time_method(design)
    tr = simulate_design(design, duration=t_end, sample_rate=npts / t_end, angle=0.0, method=method, system=system)
    tgrid = np.asarray(tr.t, float)
    w = np.asarray(tr.response, float)
    try:
        peaks = tuple(tr.spectrum(settle=0.5 * float(tgrid[-1] - tgrid[0]), max_hz=None).peaks)
    except STAGE_ERRORS:
        peaks = ()
    half = len(w) // 2
    seg = w[half:] - w[half:].mean()
    win = np.hanning(seg.size)
    spec = np.abs(np.fft.rfft(seg * win)) * 2 / win.sum()
    freq = np.fft.rfftfreq(seg.size, tgrid[1] - tgrid[0])
    return TimeResponseStage(tr, tgrid, w, freq, spec, peaks, float(t_end), SOURCES[method], f"coupler midpoint ({tr.node})")
