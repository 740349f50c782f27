"""The spectral-line labeller: integer combinations of base frequencies, simplest first."""
from __future__ import annotations

import numpy as np
import pytest

from motorlink.errors import DesignError
from motorlink.numeric.spectral_lines import (
    combination_frequency,
    combination_label,
    label_line,
    label_lines,
    label_spectrum_peaks,
    parse_label,
)
from motorlink.numeric.spectrum import amplitude_spectrum, find_peaks

# the magnetic pulsation and the crank speed of a motor-linkage, rad/s (incommensurate)
B = {"Omega0": 2 * np.pi * 50.0 * 2 / 2, "Omega1": 2 * np.pi * 7.3 * np.sqrt(2) / 2}


@pytest.mark.parametrize("m, label", [
    ((1, 0), "Omega0"),
    ((0, 3), "3*Omega1"),
    ((1, -1), "Omega0 - Omega1"),
    ((1, 2), "Omega0 + 2*Omega1"),
    ((2, -5), "2*Omega0 - 5*Omega1"),
    ((1, -9), "Omega0 - 9*Omega1"),  # 9 Omega1 = 292 < Omega0 = 314 rad/s
    ((-1, 11), "11*Omega1 - Omega0"),  # 11 Omega1 = 357 > Omega0: positive term first
])
def test_exact_combinations_get_their_label(m, label):
    f = abs(m[0] * B["Omega0"] + m[1] * B["Omega1"])
    line = label_line(f, B, max_order=12)
    assert line.label == label
    assert abs(line.error) < 1e-9 and line.order == abs(m[0]) + abs(m[1])
    assert combination_frequency(label, B) == pytest.approx(f, rel=1e-14)
    k = parse_label(label, tuple(B))
    assert abs(k[0] * B["Omega0"] + k[1] * B["Omega1"]) == pytest.approx(f, rel=1e-14)


def test_all_small_combinations_round_trip():
    """Every combination up to order 6 of two incommensurate bases is labelled as itself (the bases
    are chosen so that no two such combinations lie within the tolerance of each other)."""
    bases = {"W0": 1.0, "W1": np.sqrt(2)}
    for a in range(-6, 7):
        for b in range(-6, 7):
            if not 0 < abs(a) + abs(b) <= 6:
                continue
            f = abs(a * 1.0 + b * np.sqrt(2))
            line = label_line(f, bases, max_order=6, rtol=1e-9)
            assert set(line.coefficients) == set((a, b)) or set(line.coefficients) == set((-a, -b))
            assert np.dot(line.coefficients, [1.0, np.sqrt(2)]) == pytest.approx(f, abs=1e-12)


def test_the_simplest_match_wins_and_nothing_beyond_the_order():
    bases = {"Omega0": 1.0, "Omega1": np.sqrt(2)}
    # 0.0294 = |12 - 8 sqrt 2| would need order 20; 5 Omega0 - 3 Omega1 = 0.757 is not within 1 %
    assert label_line(0.0294, bases, max_order=6, rtol=0.01) is None
    # 1.0 matches Omega0 exactly and 3*Omega1 - 3*Omega0 = 1.243 not; with a loose tolerance the
    # order-1 label still wins over an order-5 one closer to the value
    f = 1.0 + 0.004
    assert label_line(f, bases, rtol=0.01).label == "Omega0"
    assert label_line(0.0, bases, atol=1e-3).label == "0"
    assert [ln.label if ln else None for ln in label_lines([1.0, 2 ** 0.5, 7.77], bases)] == ["Omega0", "Omega1", None]


def test_three_bases():
    bases = {"Omega0": 100.0, "Omega1": 7.0 * np.sqrt(2), "omega1": 31.4}
    f = 100.0 - 7.0 * np.sqrt(2) - 31.4
    assert label_line(f, bases, rtol=1e-9).label == "Omega0 - Omega1 - omega1"


def test_labels_the_peaks_of_a_spectrum():
    """A signal with lines at Omega0, |Omega0 - 2*Omega1| = 2*Omega1 - Omega0 and 3*Omega1 (known
    amplitudes): the FFT peaks are labelled with the combinations (tolerance: one bin)."""
    W0, W1 = 3.0, 3.0 * (np.sqrt(5) - 1) / 2
    t = np.linspace(0, 800, 40001)
    y = 1.0 * np.cos(W0 * t) + 0.1 * np.sin((W0 - 2 * W1) * t) + 0.03 * np.cos(3 * W1 * t + 0.4)
    spec = find_peaks(amplitude_spectrum(t, y), count=3)
    lab = label_spectrum_peaks(spec, {"Omega0": W0, "Omega1": W1})
    got = {p.label: p.amplitude for p in lab.peaks}
    assert set(got) == {"Omega0", "2*Omega1 - Omega0", "3*Omega1"}
    assert got["Omega0"] == pytest.approx(1.0, rel=0.03)  # Hann scalloping after refinement


@pytest.mark.parametrize("call, message", [
    (lambda: label_line(-1.0, B), "frequency = -1.0"),
    (lambda: label_line(1.0, {}), "need a mapping"),
    (lambda: label_line(1.0, {"W0": -1.0}), "bases['W0'] = -1.0"),
    (lambda: label_line(1.0, {"2x": 1.0}), "must be an identifier"),
    (lambda: label_line(1.0, B, max_order=0), "max_order = 0"),
    (lambda: label_line(1.0, B, rtol=0.0, atol=0.0), "not both 0"),
    (lambda: parse_label("Omega0 + Omega9", ("Omega0", "Omega1")), "'Omega9' is not a base frequency"),
    (lambda: parse_label("Omega0 Omega1", ("Omega0", "Omega1")), "cannot read it"),
    (lambda: parse_label("__import__('os')", ("Omega0",)), "'__import__' is not a base frequency"),
    (lambda: combination_label((1, 2, 3), ("a", "b")), "3 coefficients for 2 names"),
])
def test_bad_input_is_refused(call, message):
    with pytest.raises(DesignError, match=message.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")):
        call()
