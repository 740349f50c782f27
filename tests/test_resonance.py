"""Tests of the resonance check (conditions (1)-(7) after Eq. 37) and of the
interference diagram.

References: the paper's Section 4 statements with its own numbers (1-links
47/153/269 Hz, 2-links 54/177/313 Hz per NOTES item 15, Omega0 = 50 Hz,
Omega1 = 4.8 Hz); hand-computed detunings of constructed frequency sets; the
closed-form crossing angles of omega(phi) = 47 + 3 sin(phi) with 10*Omega1 and
the closed-form speed intervals of straight excitation lines.
"""
from __future__ import annotations


import numpy as np
import pytest

from motorlink.errors import DesignError
from motorlink.perturbation.interference import excitation_lines, interference_diagram
from motorlink.perturbation.resonance import (
    check_resonances,
    format_relation,
    parse_combination,
)

from figure_checks import assert_axis_labels, assert_has_line, assert_png, axes_of, legend_labels


def _get(report, expression):
    i = report.find(expression)
    assert i is not None, f"{expression} not reported:\n{report.table()}"
    return i, report.conditions[i]


# --- the paper's Section 4 -------------------------------------------------

def test_paper_1_links_multiple_resonance():
    # Section 4: "Omega0 - Omega1 ≈ omega1 and 10 Omega1 ≈ omega1 ... multiple resonance"
    r = check_resonances([47.0, 153.0, 269.0], 50.0, 4.8)
    i, sup = _get(r, "10*Omega1 - omega1")
    j, comb = _get(r, "Omega0 - Omega1 - omega1")
    assert sup.type == "super-harmonic" and sup.modes == (1,)
    assert comb.type == "combination" and comb.modes == (1,)
    assert sup.detuning_hz == pytest.approx(48.0 - 47.0, abs=1e-12)
    assert comb.detuning_hz == pytest.approx(45.2 - 47.0, abs=1e-12)
    assert comb.relative_detuning == pytest.approx(-1.8 / 47.0, abs=1e-12)
    assert any(i in g and j in g for g in r.multiple)
    # the paper names no primary or sub-harmonic resonance: Omega0 = 50 is 6.4 % off 47
    assert not r.of_type("primary") and not r.of_type("subharmonic-1/2")


def test_paper_2_links_multiple_resonance():
    # Section 4 with omega1 = 54 Hz (NOTES item 15): Omega0 + Omega1 ≈ omega1, 11 Omega1 ≈ omega1
    r = check_resonances([54.0, 177.0, 313.0], 50.0, 4.8)
    i, sup = _get(r, "11*Omega1 - omega1")
    j, comb = _get(r, "Omega0 + Omega1 - omega1")
    assert sup.type == "super-harmonic" and comb.type == "combination"
    assert sup.detuning_hz == pytest.approx(52.8 - 54.0, abs=1e-12)
    assert comb.detuning_hz == pytest.approx(54.8 - 54.0, abs=1e-12)
    assert any(i in g and j in g for g in r.multiple)
    # with the printed 47 Hz, 11 Omega1 = 52.8 Hz is 12 % off: the paper's claim needs 54 Hz
    assert check_resonances([47.0, 177.0, 313.0], 50.0, 4.8).find("11*Omega1 - omega1") is None


def test_kmax_bounds_super_harmonic_note16():
    # NOTES item 16: with k unbounded every omega above ~48 Hz is near some k*Omega1
    r_small = check_resonances([47.0], 50.0, 4.8, kmax=4)
    assert r_small.find("10*Omega1 - omega1") is None  # 10 > 2*kmax
    r_big = check_resonances([47.0], 50.0, 4.8, kmax=5)  # 10 = k + p with k = p = 5
    assert r_big.conditions[r_big.find("10*Omega1 - omega1")].factor.family == "(k±p)*Omega1"


# --- each of the seven types with hand detunings ---------------------------

@pytest.mark.parametrize(
    "natural, W0, W1, expr, type_, sigma",
    [
        ([31.0], 500.0, 5.0, "6*Omega1 - omega1", "super-harmonic", 30.0 - 31.0),
        ([98.0], 100.0, 1.3, "Omega0 - omega1", "primary", 100.0 - 98.0),
        ([37.0, 60.0], 120.0, 7.7, "Omega0 - 2*omega2", "subharmonic-1/2", 0.0),
        ([37.0, 60.0], 121.0, 7.7, "Omega0 - 2*omega2", "subharmonic-1/2", 121.0 - 120.0),
        ([40.0], 121.5, 0.3, "Omega0 - 3*omega1", "subharmonic-1/3", 121.5 - 120.0),
        ([30.0, 81.0], 50.0, 0.3, "Omega0 + omega1 - omega2", "combination", 80.0 - 81.0),
        ([20.0, 33.0, 104.0], 50.0, 0.3, "Omega0 + omega1 + omega2 - omega3", "combination", 103.0 - 104.0),
        ([20.0, 79.0], 50.0, 3.7, "Omega0 + 2*Omega1 + omega1 - omega2", "combination", 77.4 - 79.0),
        ([47.0], 50.0, 4.8, "Omega0 - Omega1 - omega1", "combination", 45.2 - 47.0),
        ([30.0, 61.0], 500.0, 0.7, "2*omega1 - omega2", "internal", 60.0 - 61.0),
        ([30.0, 50.0, 81.0], 500.0, 0.7, "omega1 + omega2 - omega3", "internal", 80.0 - 81.0),
    ],
)
def test_each_type_with_hand_detuning(natural, W0, W1, expr, type_, sigma):
    r = check_resonances(natural, W0, W1, kmax=12, tolerance=0.05)
    _, c = _get(r, expr)
    assert c.type == type_
    assert c.detuning_hz == pytest.approx(sigma, abs=1e-9)
    assert c.relative_detuning == pytest.approx(sigma / c.natural_hz, abs=1e-12)
    assert c.excitation_hz - c.natural_hz == pytest.approx(c.detuning_hz, abs=1e-12)
    # the relation evaluated on the base frequencies is the detuning
    base = np.r_[W0, W1, natural]
    assert np.dot(parse_combination(expr, len(natural)), base) == pytest.approx(
        sigma if expr == c.expression else -sigma, abs=1e-9
    )


def test_multiple_type_groups_conditions_sharing_a_mode():
    # Omega0 = 2 omega1 (1/2 sub-harmonic) and 2 omega1 ≈ omega2 (internal) on mode 1
    r = check_resonances([40.0, 80.5], 80.0, 0.3, kmax=2, tolerance=0.02)
    i, _ = _get(r, "Omega0 - 2*omega1")
    j, _ = _get(r, "2*omega1 - omega2")
    assert r.conditions[i].type == "subharmonic-1/2" and r.conditions[j].type == "internal"
    assert any(i in g and j in g for g in r.multiple)
    assert all(len(g) >= 2 for g in r.multiple)
    assert {id(c) for c in r.of_type("multiple")} >= {id(r.conditions[i]), id(r.conditions[j])}


def test_equal_relations_reported_once_and_ordered():
    # Omega0 - omega1 ≈ omega2 and Omega0 - omega2 ≈ omega1 are one relation
    r = check_resonances([30.0, 21.0], 50.0, 0.3, kmax=1)
    hits = [c for c in r.conditions if set(c.relation[2:]) <= {0, -1, 1} and c.relation[0] != 0
            and abs(c.relation[2]) == 1 and abs(c.relation[3]) == 1 and c.relation[1] == 0]
    assert len(hits) == 1
    rel = [abs(c.relative_detuning) for c in r.conditions]
    assert rel == sorted(rel)
    # no two conditions with the same relation up to sign
    keys = [c.relation for c in r.conditions] + [tuple(-x for x in c.relation) for c in r.conditions]
    assert len(set(keys)) == 2 * len(r.conditions)
    hit = hits[0]
    assert hit.expression in ("Omega0 - omega1 - omega2",) and hit.detuning_hz in (pytest.approx(-1.0), pytest.approx(1.0))


def test_tolerance_is_respected():
    r = check_resonances([47.0, 153.0, 269.0], 50.0, 4.8, tolerance=0.03)
    assert all(abs(c.relative_detuning) <= 0.03 for c in r.conditions)
    assert r.find("Omega0 - Omega1 - omega1") is None  # 3.8 % > 3 %
    assert r.find("10*Omega1 - omega1") is not None  # 2.1 %


# --- over the crank cycle --------------------------------------------------

def test_over_the_cycle_band_straddles_line():
    # omega1(phi) = 47 + 3 sin(phi) crosses 10*Omega1 = 48 Hz where sin(phi) = 1/3
    phi = np.linspace(0.0, 360.0, 3601)
    w1 = 47.0 + 3.0 * np.sin(np.radians(phi))
    w2 = 153.0 + 2.0 * np.cos(np.radians(phi))
    r = check_resonances(np.column_stack([w1, w2]), 50.0, 4.8, tolerance=1e-4, crank_angles_deg=phi)
    _, c = _get(r, "10*Omega1 - omega1")
    a = np.degrees(np.arcsin(1.0 / 3.0))
    crossings = [x for x in c.crank_angles_deg if abs(x - a) < 0.2 or abs(x - (180.0 - a)) < 0.2]
    assert min(abs(x - a) for x in crossings) < 0.02
    assert min(abs(x - (180.0 - a)) for x in crossings) < 0.02
    assert c.detuning_hz == pytest.approx(0.0, abs=1e-3)

    # with the 5 % tolerance: the angles are exactly the samples where |48 - w1| <= 0.05 w1
    r5 = check_resonances(np.column_stack([w1, w2]), 50.0, 4.8, crank_angles_deg=phi)
    _, c5 = _get(r5, "10*Omega1 - omega1")
    hand = set(np.round(phi[np.abs(48.0 - w1) <= 0.05 * w1], 9))
    assert hand <= set(np.round(c5.crank_angles_deg, 9))
    assert len(c5.crank_angles_deg) == len(hand) + 2  # plus the two interpolated crossings
    # 47 + 3 sin(phi) spans 44..50 Hz: Omega0 = 50 touches it at phi = 90 deg (primary)
    _, p = _get(r5, "Omega0 - omega1")
    assert p.type == "primary"
    assert p.detuning_hz == pytest.approx(0.0, abs=1e-9)
    assert 90.0 in p.crank_angles_deg
    d = r5.to_dict()["conditions"][r5.find("Omega0 - omega1")]
    assert "crank_angles_deg" in d


def test_over_the_cycle_coarse_samples_still_see_the_crossing():
    # two samples, 40 and 56 Hz, neither within 5 % of 48 Hz: the sign change is a crossing
    w = np.array([[40.0], [56.0]])
    r = check_resonances(w, 500.0, 4.8, kmax=10, crank_angles_deg=[0.0, 180.0])
    _, c = _get(r, "10*Omega1 - omega1")
    assert c.crank_angles_deg == pytest.approx((90.0,))  # linear: 40 + 16*t = 48 at t = 1/2
    assert c.detuning_hz == 0.0


def test_multiple_over_the_cycle_needs_a_common_angle():
    # mode 1 meets 10*Omega1 (48 Hz) near 0 deg and Omega0 - Omega1 (45.2 Hz) near 180 deg only
    phi = np.linspace(0.0, 350.0, 36)
    w1 = 46.6 + 1.4 * np.cos(np.radians(phi))  # 45.2 .. 48.0
    r = check_resonances(w1[:, None], 50.0, 4.8, tolerance=0.004, crank_angles_deg=phi)
    i, _ = _get(r, "10*Omega1 - omega1")
    j, _ = _get(r, "Omega0 - Omega1 - omega1")
    assert not any(i in g and j in g for g in r.multiple)
    # the same two conditions with fixed frequencies share the mode: multiple
    r_fixed = check_resonances([46.6], 50.0, 4.8)
    i2, j2 = r_fixed.find("10*Omega1 - omega1"), r_fixed.find("Omega0 - Omega1 - omega1")
    assert any(i2 in g and j2 in g for g in r_fixed.multiple)


# --- output formats --------------------------------------------------------

def test_table_summary_and_frame():
    r = check_resonances([47.0, 153.0, 269.0], 50.0, 4.8)
    txt = r.summary(top=None)
    assert "10*Omega1 - omega1" in txt and "multiple" in txt
    assert "super-harmonic" in str(r)
    df = r.to_frame()
    assert len(df) == len(r.conditions)
    assert list(df.columns[:8]) == ["rank", "type", "expression", "modes", "excitation_hz", "natural_hz",
                                    "detuning_hz", "relative_detuning"]
    assert format_relation((-1, 20, -1)) == "20*Omega1 - Omega0 - omega1"


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(natural_hz=[-47.0, 153.0]), "natural_hz"),
        (dict(natural_hz=[0.0]), "natural_hz"),
        (dict(tolerance=0.0), "tolerance"),
        (dict(tolerance=-0.1), "tolerance"),
        (dict(kmax=0), "kmax"),
        (dict(kmax=2.5), "kmax"),
        (dict(omega0_hz=-50.0), "omega0_hz"),
        (dict(omega1_hz=0.0), "omega1_hz"),
        (dict(natural_hz=[[47.0], [48.0]], crank_angles_deg=[0.0]), "crank_angles_deg"),
        (dict(natural_hz=[47.0], crank_angles_deg=[0.0]), "crank_angles_deg"),
    ],
)
def test_bad_input_names_field(kwargs, field):
    args = dict(natural_hz=[47.0, 153.0], omega0_hz=50.0, omega1_hz=4.8)
    args.update(kwargs)
    nat, w0, w1 = args.pop("natural_hz"), args.pop("omega0_hz"), args.pop("omega1_hz")
    with pytest.raises(ValueError, match=field) as e:
        check_resonances(nat, w0, w1, **args)
    assert isinstance(e.value, DesignError)


# --- interference diagram --------------------------------------------------

def test_interference_intervals_closed_form():
    tol = 0.05
    d = interference_diagram([47.0, 153.0], np.linspace(0.0, 600.0, 1201), omega0_hz=50.0, tolerance=tol,
                             operating_rpm=288.0)
    iv = {(i.line, i.mode): i for i in d.intervals}
    # 10*Omega1 in [47(1-tol), 47(1+tol)]  <=>  rpm in 60*47*(1 ± tol)/10
    a = iv[("10*Omega1", 1)]
    assert (a.rpm_low, a.rpm_high) == pytest.approx((60 * 47 * (1 - tol) / 10, 60 * 47 * (1 + tol) / 10), abs=1e-9)
    # Omega0 - Omega1 in the band  <=>  rpm in 60*(50 - 47(1 ± tol))
    b = iv[("Omega0 - Omega1", 1)]
    assert (b.rpm_low, b.rpm_high) == pytest.approx((60 * (50 - 47 * (1 + tol)), 60 * (50 - 47 * (1 - tol))), abs=1e-9)
    assert ("Omega0", 1) not in iv  # 50 Hz is 6.4 % above 47 Hz
    crit = {(c.line, c.mode): c.rpm for c in d.critical_speeds()}
    assert crit[("10*Omega1", 1)] == pytest.approx(282.0, abs=1e-9)
    assert crit[("Omega0 - Omega1", 1)] == pytest.approx(180.0, abs=1e-9)
    assert not d.is_clear(288.0)  # the paper's operating speed lies in 10*Omega1's interval
    assert "operating speed 288 rpm: inside" in d.summary()
    df = d.to_frame()
    assert len(df) == len(d.intervals) and {"rpm_low", "rpm_high", "mode", "line"} <= set(df.columns)


def test_interference_cycle_bands_and_omega0_per_speed(tmp_path):
    phi = np.linspace(0, 2 * np.pi, 72, endpoint=False)
    w = np.column_stack([47 + 2 * np.sin(phi), 153 + 5 * np.cos(phi)])
    rpm = np.linspace(60.0, 600.0, 541)
    d = interference_diagram(w, rpm, omega0_hz=10.0 * rpm / 60.0, kmax=3, tolerance=0.02)
    np.testing.assert_allclose(d.bands_hz, [[w[:, 0].min(), w[:, 0].max()], [w[:, 1].min(), w[:, 1].max()]])
    # Omega0 = 10*Omega1: the line Omega0 - Omega1 = 9*Omega1 lies in mode 1's band for
    # rpm in 60*[min(1-tol), max(1+tol)]/9
    iv = [i for i in d.intervals if i.line == "Omega0 - Omega1" and i.mode == 1]
    lo, hi = d.bands_hz[0]
    assert (iv[0].rpm_low, iv[0].rpm_high) == pytest.approx((60 * lo * 0.98 / 9, 60 * hi * 1.02 / 9), abs=1e-6)
    # the figure: every forced line drawn over the speed axis at its own frequencies, both bands in the legend
    (ax,) = axes_of(d.plot())
    freqs = d.line_frequencies()
    for ln in d.lines:
        if not np.all(freqs[ln.name] > ax.get_ylim()[1]):
            assert_has_line(ax, d.crank_rpm, freqs[ln.name])
    assert [t for t in legend_labels(ax) if "omega" in t] == [
        f"$\\omega_{{{m}}}(\\varphi_1)$: {lo:.4g}–{hi:.4g} Hz" for m, (lo, hi) in enumerate(d.bands_hz, start=1)]
    assert_axis_labels(ax, "rpm", "Hz")
    paths = d.plot(path=tmp_path / "interference.png")
    assert_png([p for p in paths if p.suffix == ".png"][0])
    # the ranked conditions as bars: without forcing, the percentage of the cycle inside the band, highest first
    report = check_resonances([47.0, 153.0, 269.0], 50.0, 4.8)
    (ax,) = axes_of(report.plot())
    shown = [report.conditions[i] for i in report.ranked()[:15]]
    assert shown
    np.testing.assert_allclose([b.get_width() for b in ax.patches], [100 * c.dwell_fraction for c in shown],
                               rtol=1e-12)
    assert "(%)" in ax.get_xlabel()
    rp = report.plot(path=tmp_path / "report.png")
    assert_png([p for p in rp if p.suffix == ".png"][0])


def test_interference_without_omega0_and_bad_input():
    d = interference_diagram([[40.0, 50.0]], [0.0, 600.0], omega0_hz=None, kmax=2, bands=True)
    assert [ln.name for ln in d.lines] == ["Omega1", "2*Omega1"]
    assert [ln.name for ln in excitation_lines(1)] == ["Omega1", "Omega0", "Omega0 + Omega1", "Omega0 - Omega1"]
    with pytest.raises(DesignError, match="crank_rpm"):
        interference_diagram([47.0], [100.0, 50.0])
    with pytest.raises(DesignError, match="tolerance"):
        interference_diagram([47.0], [0.0, 100.0], tolerance=0.0)
    with pytest.raises(DesignError, match="kmax"):
        interference_diagram([47.0], [0.0, 100.0], kmax=0)
    with pytest.raises(DesignError, match="natural_hz"):
        interference_diagram([-47.0], [0.0, 100.0])
    with pytest.raises(DesignError, match="omega0_hz"):
        interference_diagram([47.0], [0.0, 100.0], omega0_hz=[50.0, 50.0, 50.0])
