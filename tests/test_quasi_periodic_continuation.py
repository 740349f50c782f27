"""Continuation of quasi-periodic tori, the QuasiPeriodicBranch result and `motorlink frc --quasi-periodic`.

References: the closed-form receptance of a linear oscillator; the collocation FRC of
:mod:`motorlink.numeric.continuation` (a different discretisation and continuation code) for the
one-tone limit; CVODES runs started on the computed tori for their stability.
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

import motorlink.numeric as mn
from motorlink.cli import main
from motorlink.errors import DesignError
from motorlink.numeric.torus_problem import torus_problem_from_oscillator_file
from motorlink.numeric.qp_continuation import TorusContinuationOptions, continue_torus
from motorlink.numeric.qp_results import QuasiPeriodicBranch

TWO_TONE = "examples/oscillators/duffing_two_tone.toml"


def duffing_two_tone(F1: float, alpha: float = 0.05, zeta: float = 0.05):
    """q'' + 2 zeta q' + q + alpha q^3 = 0.3 cos(Omega0 t) + F1 cos(Omega1 t), Omega1 = 2 sqrt(2)."""
    return mn.PeriodicProblem.from_second_order(
        [[1.0]], [[2 * zeta]], [[1.0]], nonlinear=lambda q, v, t, p: [p["alpha"] * q[0] ** 3],
        forcing=[("Omega0", [0.3], [0.0]), ("Omega1", ("F1", [1.0]), [0.0])],
        params={"Omega0": 0.8, "Omega1": 2 * np.sqrt(2), "alpha": alpha, "F1": F1}, frequency="Omega0",
        torus=("Omega0", "Omega1"))


def linear_two_tone(zeta=0.05):
    return mn.PeriodicProblem.from_second_order(
        [[1.0]], [[2 * zeta]], [[1.0]], forcing=[("Omega0", [0.2], [0.0]), ("Omega1", ("F1", [1.0]), [0.0])],
        params={"Omega0": 0.5, "Omega1": 1.7 * np.sqrt(2), "F1": 0.3}, frequency="Omega0",
        torus=("Omega0", "Omega1"))


def receptance(W, zeta=0.05):
    return 1.0 / np.abs(1 - W**2 + 2j * zeta * W)


def test_linear_torus_branch_in_a_frequency_and_in_an_amplitude_matches_the_receptance():
    pr = linear_two_tone()
    opts = TorusContinuationOptions(harmonics=2, step=0.05, max_step=0.2)
    br = continue_torus(pr, "Omega0", (0.5, 1.5), options=opts)
    assert br.status == "success" and br.parameter[-1] == 1.5 and len(br) > 10
    assert_allclose(br.line_amplitude("Omega0"), 0.2 * receptance(br.parameter), rtol=1e-10)
    assert_allclose(br.line_amplitude((0, 1)), 0.3 * receptance(pr.params["Omega1"]), rtol=1e-10)
    assert_allclose(br.line_amplitude("Omega0 - Omega1"), 0.0, atol=1e-13)  # no combination tones
    assert np.all(br.stable) and not br.special_points
    assert_allclose(br.exponents.real, -0.05, atol=1e-12)
    # any parameter: the forcing amplitude of the second tone
    bf = continue_torus(pr, "F1", (0.0, 1.0), options=TorusContinuationOptions(harmonics=2, stability_harmonics=1))
    assert_allclose(bf.line_amplitude("Omega1"), bf.parameter * receptance(pr.params["Omega1"]), rtol=1e-10,
                    atol=1e-14)
    assert bf.parameter[-1] == 1.0
    assert_allclose(bf.exponents.real, -0.05, atol=1e-12)  # a one-harmonic Hill basis suffices here


def test_tied_frequencies_follow_the_continuation_parameter():
    """A 'crank speed' sweep with the second tone at a fixed irrational ratio: Omega1 = sqrt(5) * Omega0.
    Both lines follow the receptance at their own frequency (closed form)."""
    pr = linear_two_tone()
    r = np.sqrt(5)
    br = continue_torus(pr, "Omega0", (0.3, 0.8), tied={"Omega1": r},
                        options=TorusContinuationOptions(harmonics=2, step=0.05, max_step=0.2))
    assert br.status == "success" and br.tied == {"Omega1": r}
    assert_allclose(br.frequencies[:, 1], r * br.parameter, rtol=1e-15)
    assert_allclose(br.line_amplitude("Omega0"), 0.2 * receptance(br.parameter), rtol=1e-10)
    assert_allclose(br.line_amplitude("Omega1"), 0.3 * receptance(r * br.parameter), rtol=1e-10)
    assert br.torus(2).params["Omega1"] == pytest.approx(r * br.parameter[2])
    with pytest.raises(DesignError, match="tied"):
        continue_torus(pr, "Omega0", (0.3, 0.8), tied={"Omega0": 2.0})
    with pytest.raises(DesignError, match="must stay > 0"):
        continue_torus(pr, "F1", (0.0, 1.0), tied={"Omega1": 1.0})  # Omega1 = F1 would pass through 0


def test_sparse_bordered_system_gives_the_dense_branch(monkeypatch):
    """Above DENSE_LIMIT unknowns the corrector and tangent use scipy.sparse + SuperLU: forced here on a
    small branch, it reproduces the dense one."""
    import motorlink.numeric.quasi_periodic as qpm

    pr = duffing_two_tone(0.2)
    opts = TorusContinuationOptions(harmonics=3, step=0.05, stability=False)
    dense = continue_torus(pr, "Omega0", (0.8, 0.9), options=opts)
    monkeypatch.setattr(qpm, "DENSE_LIMIT", 10)
    sparse = continue_torus(pr, "Omega0", (0.8, 0.9), options=opts)
    assert len(sparse) == len(dense)
    assert_allclose(sparse.coefficients, dense.coefficients, atol=1e-10)


@pytest.fixture(scope="module")
def one_tone_limit():
    """The torus branch with F1 = 0 is the periodic Duffing FRC."""
    opts = TorusContinuationOptions(harmonics=5, step=0.05, max_step=0.2)
    br = continue_torus(duffing_two_tone(0.0), "Omega0", (0.8, 1.6), options=opts)
    frc = mn.frequency_response(mn.duffing_example(damping=0.1, alpha=0.05, force=0.3), "Omega", (0.8, 1.6))
    return br, frc


def test_one_tone_limit_reproduces_the_collocation_frc(one_tone_limit):
    """Folds of the torus branch (H = 5, F1 = 0) against collocation (20 x 4) of the same Duffing
    oscillator: fold frequencies within 1e-7 (measured ~1e-10) and amplitudes there within 1e-5 (the
    H = 5 truncation, error estimate 3e-5 at the peak); stability: unstable exactly on the middle
    branch, a real exponent zero at the folds (within 1e-5), and on the middle branch the exponents'
    real parts equal log|mu|/T of the collocation multipliers at the same frequency."""
    br, frc = one_tone_limit
    assert br.status == "success"
    folds_t = sorted(br.folds, key=lambda s: s.parameter)
    folds_c = sorted(frc.folds, key=lambda s: s.parameter)
    assert len(folds_t) == 2 and len(folds_c) == 2
    f_torus = [s.parameter for s in folds_t]
    assert_allclose(f_torus, [s.parameter for s in folds_c], atol=1e-7)
    amp = br.line_amplitude("Omega0")
    assert_allclose([amp[s.index] for s in folds_t], [s.first_harmonic[0] for s in folds_c], atol=1e-5)
    lo, hi = f_torus
    i_fold = [s.index for s in br.folds]
    middle = np.zeros(len(br), dtype=bool)
    middle[min(i_fold) + 1:max(i_fold)] = True
    assert np.all(~br.stable[middle]) and np.all(br.stable[~middle & (np.arange(len(br)) != i_fold[0])
                                                           & (np.arange(len(br)) != i_fold[1])])
    for s in br.folds:  # a real exponent crosses zero at the fold
        assert abs(s.exponents.real.max()) < 1e-5
    # one middle-branch point against the collocation multipliers (same Omega, same amplitude)
    k = int(np.flatnonzero(middle)[len(np.flatnonzero(middle)) // 2])
    Om, a = br.parameter[k], br.line_amplitude("Omega0")[k]
    j = int(np.argmin(np.abs(frc.parameter - Om) + np.abs(frc.first_harmonic[:, 0] - a)))
    orbit = mn.solve_orbit(mn.duffing_example(damping=0.1, alpha=0.05, force=0.3), params={"Omega": Om},
                           guess=frc.orbit(j))
    assert abs(orbit.first_harmonic[0] - a) < 1e-6  # the same (middle-branch) orbit
    ref = np.sort(np.log(np.abs(orbit.multipliers)) / orbit.period)[::-1]
    assert ref[0] > 0
    assert_allclose(np.sort(br.exponents[k].real)[::-1], ref, atol=1e-6)


def test_two_tone_branch_stability_against_time_integration():
    """Two-tone Duffing through the primary resonance of Omega0: two folds, the middle branch unstable.
    A CVODES run started on an unstable torus leaves it; one started on a stable torus stays."""
    pr = duffing_two_tone(0.4)
    br = continue_torus(pr, "Omega0", (0.9, 1.4), options=TorusContinuationOptions(harmonics=5, step=0.05))
    assert br.status == "success" and len(br.folds) == 2
    assert np.max(br.trace_defect) < 1e-8  # sum Re = -2 zeta
    assert np.max(br.error_estimate) < 1e-3  # H = 5: 7e-4 on the upper branch
    unstable = np.flatnonzero(~br.stable)
    k = int(unstable[np.argmax(br.exponents[unstable].real.max(axis=1))])  # growth rate 0.016
    tor = br.torus(k)
    te = np.linspace(0.0, 1000.0, 2001)
    run = mn.simulate(pr, (0, 1000.0), tor.evaluate(0.0)[0], params={"Omega0": br.parameter[k]}, t_eval=te,
                      rtol=1e-10, atol=1e-12)
    dev = np.abs(run.x[:, 0] - tor.evaluate(te)[:, 0])
    assert dev[:20].max() < 1e-3 and dev[-200:].max() > 0.5  # starts on it (HB error 8e-5), leaves it
    te = np.linspace(0.0, 250.0, 501)
    s = int(np.flatnonzero(br.stable & (br.peak_to_peak[:, 0] > np.median(br.peak_to_peak[:, 0])))[-1])
    tor = br.torus(s)
    run = mn.simulate(pr, (0, 250.0), tor.evaluate(0.0)[0], params={"Omega0": br.parameter[s]}, t_eval=te,
                      rtol=1e-10, atol=1e-12)
    dev = np.max(np.abs(run.x[:, 0] - tor.evaluate(te)[:, 0]))
    assert dev < 20 * tor.error_estimate * np.max(np.abs(run.x[:, 0]))  # stays, within the HB error


def test_branch_outputs(one_tone_limit, tmp_path):
    br, _ = one_tone_limit
    d = br.to_dict()
    frc_keys = {"parameter_name", "method", "status", "message", "parameter", "peak_to_peak", "stable",
                "state_names", "special_points", "success", "stop_reason", "requested_range", "covered_range",
                "error_estimate", "error_tolerance", "error_estimates"}
    assert frc_keys <= set(mn.frequency_response(mn.duffing_example(), "Omega", (0.5, 0.6)).to_dict())
    assert frc_keys <= set(d)
    assert {"frequencies", "lines", "line_amplitudes", "floquet_exponents"} <= set(d)
    assert d["requested_range"] == [0.8, 1.6] and d["stop_reason"] == "reached_end" and d["success"]
    assert d["error_estimate"] == max(d["error_estimates"]) < d["error_tolerance"]
    assert d["special_points"][0]["type"] == "fold"
    back = QuasiPeriodicBranch.from_dict(json.loads(br.to_json()))
    assert_allclose(back.coefficients, br.coefficients)
    assert_allclose(back.torus(3).evaluate(np.linspace(0, 5, 7)), br.torus(3).evaluate(np.linspace(0, 5, 7)))
    df = br.to_frame()
    assert {"Omega0", "q0_peak_to_peak", "q0_rms", "q0_Omega0", "q0_Omega1", "stable", "special",
            "max_real_exponent"} <= set(df.columns)
    assert (df["special"] == "fold").sum() == 2
    assert "fold at" in br.summary()
    br.plot(tmp_path / "b.png", amplitude="Omega0")
    assert (tmp_path / "b.png").stat().st_size > 1000
    p = br.save(tmp_path / "b.json")
    with pytest.raises(FileExistsError):
        br.save(p)
    assert QuasiPeriodicBranch.load(p).status == br.status


def test_refine_a_branch_from_a_coarse_torus():
    """Start a finer continuation on the UPPER branch of a coarse one (Newton from zero finds another
    torus there): the finer branch starts on the same torus (amplitudes within the coarse error)."""
    pr = duffing_two_tone(0.2)
    coarse = continue_torus(pr, "Omega0", (0.9, 1.4), options=TorusContinuationOptions(harmonics=3, stability=False))
    upper = [i for i in range(len(coarse)) if coarse.parameter[i] > 1.125 and coarse.line_amplitude("Omega0")[i] > 2]
    i = upper[0]
    w = float(coarse.parameter[i])
    fine = continue_torus(pr, "Omega0", (w, 1.13), start=coarse.torus(i),
                          options=TorusContinuationOptions(harmonics=5, stability=False))
    assert abs(fine.line_amplitude("Omega0")[0] - coarse.line_amplitude("Omega0")[i]) < 1e-2
    from_zero = continue_torus(pr, "Omega0", (w, 1.13), options=TorusContinuationOptions(harmonics=5, stability=False))
    assert abs(from_zero.line_amplitude("Omega0")[0] - fine.line_amplitude("Omega0")[0]) > 0.5  # another torus


def test_inaccurate_branch_says_so():
    br = continue_torus(duffing_two_tone(0.4, alpha=1.0), "Omega0", (0.9, 1.0),
                        options=TorusContinuationOptions(harmonics=1, stability=False, error_tolerance=1e-6))
    assert br.status == "inaccurate" and "raise harmonics" in br.message


@pytest.mark.parametrize("kw, message", [
    ({"harmonics": 0}, "harmonics = 0"),
    ({"step": 1.0, "max_step": 0.5}, "min_step <= step <= max_step"),
    ({"max_points": 1}, "max_points = 1"),
    ({"harmonics": 3, "stability_harmonics": 4}, "stability_harmonics = 4"),
])
def test_bad_options(kw, message):
    with pytest.raises(DesignError, match=message):
        TorusContinuationOptions(**kw)


def test_bad_range_and_parameter():
    pr = linear_two_tone()
    with pytest.raises(DesignError, match="lam_range"):
        continue_torus(pr, "Omega0", (1.0, 1.0))
    with pytest.raises(DesignError, match="must stay > 0"):
        continue_torus(pr, "Omega0", (-1.0, 1.0))
    with pytest.raises(DesignError, match="'nope' is not a parameter"):
        continue_torus(pr, "nope", (0.0, 1.0))


# ---------------------------------------------------------------- oscillator files and CLI
def test_torus_problem_from_file_has_both_forms():
    pr = torus_problem_from_oscillator_file(TWO_TONE)
    assert pr.torus_frequencies == ("Omega0", "Omega1")
    x = np.array([0.3, -0.2])
    p = pr.param_vector()
    t = 1.7
    th = [p[pr.index("Omega0")] * t, p[pr.index("Omega1")] * t]
    assert_allclose(np.asarray(pr.torus_rhs(th, x, p)).ravel(), np.asarray(pr.rhs(t, x, p)).ravel(), atol=1e-14)


def test_combination_arguments_and_bad_files(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[system]\ncoordinates = ["u"]\nequations = ["u\'\' + u = cos((W0 - 2*W1)*t + 0.3)"]\n'
                 '[parameters]\nW0 = 1.0\nW1 = 0.7\n')
    pr = torus_problem_from_oscillator_file(f)
    p = pr.param_vector()
    assert_allclose(np.asarray(pr.torus_rhs([0.4, 1.1], [0.0, 0.0], p)).ravel()[1], np.cos(0.4 - 2.2 + 0.3))
    g = tmp_path / "g.toml"
    g.write_text('[system]\ncoordinates = ["u"]\nequations = ["u\'\' + u = cos(W0*t/2) + cos(W1*t)"]\n'
                 '[parameters]\nW0 = 1.0\nW1 = 0.7\n')
    with pytest.raises(DesignError, match="integers k0, k1"):
        torus_problem_from_oscillator_file(g)
    with pytest.raises(DesignError, match="exactly two frequency parameters"):
        torus_problem_from_oscillator_file("examples/oscillators/duffing_primary.toml")
    with pytest.raises(DesignError, match="not parameters"):
        torus_problem_from_oscillator_file(TWO_TONE, frequencies="Omega0,W9")


def test_cli_frc_quasi_periodic(capsys, tmp_path):
    rc = main(["frc", TWO_TONE, "--quasi-periodic", "--parameter", "Omega0", "--range", "0.6:0.7",
               "--harmonics", "3", "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["method"] == "quasi_periodic_harmonic_balance" and d["parameter"][-1] == 0.7
    assert d["frequency_names"] == ["Omega0", "Omega1"] and all(d["stable"])
    rc = main(["frc", TWO_TONE, "--quasi-periodic", "Omega0,Omega1", "--range", "0.6:0.65", "--harmonics", "3"])
    assert rc == 0 and "QuasiPeriodicBranch" in capsys.readouterr().out
    assert main(["frc", TWO_TONE, "--quasi-periodic", "--range", "0.6:0.65", "--harmonics", "3", "--coordinate", "u_dot",
                 "--plot", str(tmp_path / "v.png")]) == 0
    assert (tmp_path / "v.png").stat().st_size > 1000
    capsys.readouterr()
    assert main(["frc", TWO_TONE, "--quasi-periodic", "--range", "0.6:0.65", "--coordinate", "w"]) == 1
    assert "not a state" in capsys.readouterr().err
    assert main(["frc", "paper-1links", "--quasi-periodic", "--range", "1:2"]) == 1
    assert "magnetic path" in capsys.readouterr().err
    assert main(["frc", TWO_TONE, "--quasi-periodic", "--range", "0.6:0.7", "--collocation", "10,3"]) == 1
    assert "not --collocation" in capsys.readouterr().err


def test_stability_change_at_the_mathieu_tongue_edge():
    """The torus of q'' + 0.02 q' + (1 + 0.2 cos Omega1 t) q = 0.1 cos Omega0 t continued in Omega1 into
    the principal tongue: the located stability change equals the tongue edge where the Mathieu
    monodromy gives log|mu|/T = 0 (brentq to 1e-13 on the scipy DOP853 monodromy).  Tolerance 1e-8
    (measured 5e-14).  One exponent family crosses: mechanism 'single'."""
    from scipy.optimize import brentq

    from test_quasi_periodic import mathieu_monodromy_exponents, mathieu_torus

    br = continue_torus(mathieu_torus(2.3), "Omega1", (2.3, 2.0), options=TorusContinuationOptions(harmonics=7))
    edge = brentq(lambda W: mathieu_monodromy_exponents(W)[0], 2.0, 2.3, xtol=1e-13)
    (sc,) = br.special_points
    assert sc.kind == "stability_change" and sc.mechanism == "single"
    assert abs(sc.parameter - edge) < 1e-8
    assert br.stable[0] and not br.stable[-1]


def test_secondary_hopf_of_a_torus_at_the_quenching_threshold():
    """Van der Pol q'' - mu (1 - q^2) q' + q = F0 cos(Omega0 t) + 10 cos(Omega1 t), Omega0 = 3.1,
    Omega1 = 3.1 sqrt(2) (no resonance of the free frequency 1 with any line or combination up to
    order 2).  First-order averaging of the variational equation (the free oscillation in the
    non-resonant forced field, Nayfeh & Mook 1979 ch. 4, asynchronous quenching): growth rate
    (mu / 2)(1 - (A0^2 + A1^2) / 2), A_i the line amplitudes.  The torus is stable while the lines
    quench the free oscillation; lowering F0 it loses stability by a complex pair (mechanism 'pair':
    a 3-torus is born) where the rate crosses 0.  Tolerances: the rate 1e-5 absolute (O(mu^2)
    = 4e-4 times a small coefficient; measured 3e-7), the threshold 1e-4 relative (measured 4e-6)."""
    mu = 0.02
    pr = mn.PeriodicProblem.from_second_order(
        [[1.0]], [[0.0]], [[1.0]], nonlinear=lambda q, v, t, p: [-p["mu"] * (1 - q[0] ** 2) * v[0]],
        forcing=[("Omega0", ("F0", [1.0]), [0.0]), ("Omega1", [10.0], [0.0])],
        params={"Omega0": 3.1, "Omega1": 3.1 * np.sqrt(2), "F0": 16.0, "mu": mu}, frequency="Omega0",
        torus=("Omega0", "Omega1"))
    br = continue_torus(pr, "F0", (16.0, 6.0), options=TorusContinuationOptions(harmonics=5, step=0.1, max_step=0.5))
    rate = 0.5 * mu * (1 - 0.5 * (br.line_amplitude("Omega0") ** 2 + br.line_amplitude("Omega1") ** 2))
    assert_allclose(br.exponents.real.max(axis=1), rate, atol=1e-5)
    (sc,) = br.special_points
    assert sc.kind == "stability_change" and sc.mechanism == "pair"
    i = int(np.flatnonzero(np.diff(np.sign(rate)))[0])
    f_avg = br.parameter[i] - rate[i] * (br.parameter[i + 1] - br.parameter[i]) / (rate[i + 1] - rate[i])
    assert abs(sc.parameter / f_avg - 1) < 1e-4
    assert br.stable[0] and not br.stable[-1]
