"""The main job's time response and harmonic-balance stages, made cheaper, give the results of
the paths they replace (issue 15, goal 5).

* The frozen coupled Eq. (34) in the split modal form (:func:`motorlink.model.coupled_motion.
  coupled_split_form`) is the same system of equations as the direct form, checked on the
  right-hand side itself, and its integration agrees with a tight CVODES reference of the
  direct form on a short record.
* Its factored form ẏ = A y + B r(t, C y) (everything linear and constant in A) is the same
  right-hand side, and the exponential integrator of it (``method="exponential"``) agrees with a
  tight CVODES reference on one crank period at least as well as CVODES at its default tolerances
  does, or within 1e-8 of the record's size.
* Hill's multipliers per uncoupled block equal those of the whole Hill matrix; a
  discretisation reused for other parameter values (the harmonic-balance cases of a design)
  gives the branch of a fresh one.

No timing is asserted (speed lives in ``benchmarks/bench_main_job.py``).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from motorlink.analysis import design_response as dr
from motorlink.analysis.design_modal import EPSILON_TERMS, modal_coefficients, modal_problem
from motorlink.model import build_system
from motorlink.numeric.continuation import frequency_response
from motorlink.numeric.floquet import hill_blocks, hill_multipliers
from motorlink.numeric.options import ContinuationOptions, HarmonicBalanceOptions
from motorlink.numeric.solvers import make_discretization


@pytest.fixture(scope="module")
def system():
    return build_system("paper-1links")


# ----------------------------------------------------------------- split form of Eq. (34)
def test_split_form_right_hand_side_is_the_direct_eq34(system):
    """At random states and times, the split form's ẏ mapped back to x = [z, ż, T_d] (z = Ψ(η_p + ζ))
    equals the direct coupled Eq. (34) to 1e-11 of its size: the same equations, exactly
    rewritten (measured 2e-15)."""
    sf = dr._split_form(system, 0.0, False)
    eq = system.coupled_equations("frozen", angle=0.0)
    n1 = sf.psi.shape[0]
    Pinv = np.linalg.inv(sf.psi)
    rng = np.random.default_rng(1)
    for t in (0.0, 0.013, 0.21):
        x = np.concatenate([rng.normal(size=n1) * 1e-4, rng.normal(size=n1) * 1e-2, [rng.normal()]])
        e, de = sf.particular(np.array([t]))
        dde = (np.exp(1j * sf.frequencies * t)[None, :] * sf.eta_p * (1j * sf.frequencies) ** 2).sum(axis=1).real
        y = np.concatenate([Pinv @ x[:n1] - e[0], Pinv @ x[n1:2 * n1] - de[0], x[2 * n1:]])
        dy = np.asarray(sf.ode(t, y)).ravel()
        dx = np.concatenate([sf.psi @ (dy[:n1] + de[0]), sf.psi @ (dy[n1:2 * n1] + dde), dy[2 * n1:]])
        ref = np.asarray(eq(t, x)).ravel()
        for sl in (slice(0, n1), slice(n1, 2 * n1), slice(2 * n1, None)):
            assert np.abs(dx[sl] - ref[sl]).max() <= 1e-11 * np.abs(ref[sl]).max()


def test_split_form_against_a_tight_reference():
    """30 ms from rest (the start-up transient of every mode): the default (split form) record
    of the coupler midpoint and the rotor angle agree with the direct form at rtol 1e-10,
    atol 1e-14 within 1e-9 of their size (measured 1.6e-11 and 9e-13; the direct form at the
    default tolerances 1.1e-11 and 6e-13), and with the direct form at the default tolerances."""
    kw = dict(duration=0.03, sample_rate=5000.0)
    new = dr.simulate_design("paper-1links", **kw)
    assert new.stats["formulation"] == "split"
    ref = dr.simulate_design("paper-1links", formulation="direct", rtol=1e-10, atol=1e-14, **kw)
    old = dr.simulate_design("paper-1links", formulation="direct", **kw)
    assert old.stats["formulation"] == "direct"
    for other in (ref, old):
        assert np.abs(new.response - other.response).max() <= 1e-9 * np.abs(other.response).max()
        assert np.abs(new.rotor_angle - other.rotor_angle).max() <= 1e-9 * np.abs(other.rotor_angle).max()


@pytest.mark.parametrize("mean, lag", [(False, True), (True, True), (False, False)])
def test_split_form_semilinear_parts_are_its_right_hand_side(system, mean, lag):
    """A y + B r(t, C y) equals the split form's ``ode`` at random states and times (1e-13 of its
    size; measured 7e-17 with the Kloss lag, 2e-16 without it: τ = 0, T_d = −c_e δ̇ at once),
    with and without the mean load; C reads only the motor DOFs of ζ."""
    sf = dr._split_form(system, 0.0, mean, tau=None if lag else 0.0)
    n1 = sf.psi.shape[0]
    assert sf.linear.shape == (2 * n1 + 1, 2 * n1 + 1)
    assert not np.any(sf.remainder_in[:, n1:])
    rng = np.random.default_rng(2)
    for t in (0.0, 0.013, 0.21):
        y = np.concatenate([rng.normal(size=n1) * 1e-4, rng.normal(size=n1) * 1e-2, [rng.normal() if lag else 0.0]])
        ref = np.asarray(sf.ode(t, y)).ravel()
        got = sf.linear @ y + sf.remainder_out @ np.asarray(sf.remainder(t, sf.remainder_in @ y)).ravel()
        assert np.abs(got - ref).max() <= 1e-13 * np.abs(ref).max()


def test_exponential_method_against_a_tight_reference():
    """One crank period at the main job's 1000 samples per period: ``method="exponential"`` (one
    step per sample, h = 0.21 ms, against ~0.85 µs of BDF) and CVODES at its defaults (rtol 1e-8,
    atol 1e-12) against CVODES at rtol 1e-11, atol 1e-15. The exponential record of the coupler
    midpoint w and the rotor angle δ is within max(the default's error, 1e-8 of the record's
    size) (measured: w 1.3e-11 against the default's 1.1e-10, δ 3.5e-11 against 1.5e-11); its
    step-doubling estimate is reported, within the tolerance and within x10 of the error of w."""
    T = 2 * math.pi / 30.159289474462014
    kw = dict(duration=T, sample_rate=1000 / T)
    ref = dr.simulate_design("paper-1links", rtol=1e-11, atol=1e-15, **kw)
    old = dr.simulate_design("paper-1links", **kw)
    new = dr.simulate_design("paper-1links", method="exponential", **kw)
    assert new.method == "exponential" and new.stats["formulation"] == "split"
    assert new.stats["error_estimate"] <= 1.0 and new.stats["eigenbasis"]
    for get in (lambda r: r.response, lambda r: r.rotor_angle):
        size = np.abs(get(ref)).max()
        err_old = np.abs(get(old) - get(ref)).max()
        err_new = np.abs(get(new) - get(ref)).max()
        assert err_new <= max(err_old, 1e-8 * size)
    err_w = np.abs(new.response - ref.response).max() / np.abs(ref.response).max()
    assert 0.1 <= new.stats["response_error_estimate"] / err_w <= 10


def test_exponential_method_input_is_validated():
    with pytest.raises(dr.DesignError, match="method = 'exponential' integrates the split form"):
        dr.simulate_design("paper-1links", duration=0.01, method="exponential", formulation="direct")
    with pytest.raises(dr.DesignError, match="method = 'exponential' integrates the split form"):
        dr.simulate_design("paper-1links", duration=0.01, method="exponential", model="modal")


def test_split_formulation_input_is_validated():
    with pytest.raises(dr.DesignError, match="formulation"):
        dr.simulate_design("paper-1links", duration=0.01, formulation="fast")
    with pytest.raises(dr.DesignError, match="formulation = 'split' applies"):
        dr.simulate_design("paper-1links", duration=0.01, formulation="split", method="scipy")


# ----------------------------------------------------------------- Hill blocks, shared discretisations
def test_hill_multipliers_per_block_equal_the_whole_matrix(system):
    """A matrix that is block diagonal after a permutation: :func:`hill_blocks` finds the blocks
    from its pattern and their spectra make up the whole spectrum. The Hill matrix of the paper's
    Eq. (36) (3 modes, H = 14, at three crank speeds): the multipliers from its blocks equal those
    of the whole matrix (1e-12)."""
    rng = np.random.default_rng(3)
    sizes = [4, 6, 6, 6]
    n = sum(sizes)
    A = np.zeros((n, n))
    o = 0
    for s in sizes:
        A[o:o + s, o:o + s] = rng.normal(size=(s, s))
        o += s
    perm = rng.permutation(n)
    Ap = A[np.ix_(perm, perm)]
    blocks = hill_blocks(*np.nonzero(Ap), n)
    assert sorted(len(b) for b in blocks) == sorted(sizes)
    parts = np.concatenate([np.linalg.eigvals(Ap[np.ix_(b, b)]) for b in blocks])
    np.testing.assert_allclose(np.sort_complex(parts), np.sort_complex(np.linalg.eigvals(Ap)), rtol=0, atol=1e-10)

    ms = system.modal(system.dofmap.n_independent, angle=0.0)
    co = modal_coefficients(ms, (1, 2, 3))
    pr, params = dr._scaled_force_problem(co, tuple(EPSILON_TERMS), 1.0)
    disc = make_discretization(pr, "Omega1", params=params, method="harmonic_balance",
                               harmonic_balance=HarmonicBalanceOptions(harmonics=14))
    assert len(disc.hill_blocks) > 1
    key = lambda m: sorted(m.tolist(), key=lambda z: (round(z.real, 9), round(z.imag, 9)))  # noqa: E731
    for f in (0.95, 1.0, 1.05):
        w = np.concatenate([rng.normal(size=disc.n) * 1e-5, [f * float(co.omega[0]) / 6]])
        Hm = disc.hill_matrix(w)
        whole = hill_multipliers(Hm, disc.period(w), disc.nx)
        np.testing.assert_allclose(np.array(key(disc.multipliers(w))), np.array(key(whole)), rtol=0, atol=1e-12)


@pytest.mark.filterwarnings("ignore:harmonic_balance Omega1")
def test_shared_force_problem_gives_the_scaled_problems_branch(system):
    """One case of the paper's design: the branch of the shared problem (force scale a
    parameter, the discretisation built once per design) equals the branch of
    ``modal_problem(co.scaled(s))`` built for the case, as before: the same points, amplitudes
    and stability, multipliers to 1e-9."""
    ms = system.modal(system.dofmap.n_independent, angle=0.0)
    co = modal_coefficients(ms, (1, 2, 3))
    terms = tuple(EPSILON_TERMS)
    scale = 1.2092696999891743
    shared, params = dr._scaled_force_problem(co, terms, scale)
    again, _ = dr._scaled_force_problem(modal_coefficients(ms, (1, 2, 3)), terms, 0.5)
    assert again is shared  # the same problem for every case of the design
    own = modal_problem(co.scaled(scale), frequency="Omega1", epsilon_terms=terms, forcing="fixed")
    hb = HarmonicBalanceOptions(harmonics=5)
    opts = ContinuationOptions(step=0.02, max_step=0.05, max_points=600, stability=True, progress=False)
    wj = float(co.omega[0])
    lam = (0.97 * wj / 6, 1.03 * wj / 6)
    a = frequency_response(shared, "Omega1", lam, method="harmonic_balance", harmonic_balance=hb, options=opts,
                           params=params)
    b = frequency_response(own, "Omega1", lam, method="harmonic_balance", harmonic_balance=hb, options=opts)
    assert len(a) == len(b) > 10
    np.testing.assert_allclose(a.parameter, b.parameter, rtol=1e-9)
    sa, sb = np.asarray(a.solutions), np.asarray(b.solutions)
    assert np.abs(sa[:, :-1] - sb[:, :-1]).max() <= 1e-9 * np.abs(sb[:, :-1]).max()
    assert np.array_equal(a.stable, b.stable)
    key = lambda m: sorted(m.tolist(), key=lambda z: (round(z.real, 8), round(z.imag, 8)))  # noqa: E731
    for ma, mb in zip(a.multipliers, b.multipliers):
        np.testing.assert_allclose(np.array(key(ma)), np.array(key(mb)), rtol=0, atol=1e-9)


def test_discretisation_for_other_parameters_shares_the_built_functions(system):
    """make_discretization for a second parameter value: the Functions of the first, its own
    parameter vector."""
    ms = system.modal(system.dofmap.n_independent, angle=0.0)
    co = modal_coefficients(ms, (1, 2))
    pr, _ = dr._scaled_force_problem(co, tuple(EPSILON_TERMS), 1.0)
    hb = HarmonicBalanceOptions(harmonics=4)
    d1 = make_discretization(pr, "Omega1", params={"force_scale": 1.0}, method="harmonic_balance", harmonic_balance=hb)
    d2 = make_discretization(pr, "Omega1", params={"force_scale": 2.0}, method="harmonic_balance", harmonic_balance=hb)
    assert d1 is not d2 and d1.jac_res is d2.jac_res
    assert d1.p_base[2] == 1.0 and d2.p_base[2] == 2.0
    assert make_discretization(pr, "Omega1", params={"force_scale": 2.0}, method="harmonic_balance",
                               harmonic_balance=hb) is d2
    w = np.zeros(d1.n + 1)
    w[-1] = float(co.omega[0]) / 6
    r1 = d1.residual(w, d1.p_base, np.zeros(0))
    r2 = d2.residual(w, d2.p_base, np.zeros(0))
    assert np.allclose(np.asarray(r2), 2 * np.asarray(r1), rtol=1e-12, atol=0)  # linear in the force at u = 0
    assert math.isfinite(float(np.abs(np.asarray(r1)).max()))


def test_time_method_picks_the_exponential_integrator_only_where_the_split_form_holds():
    """``time_method`` (main job, ``simulate --model full``): the exponential integrator for the full
    model with the motor and frozen matrices, CVODES for the air-gap path (eccentricity or
    unbalance: outside the split form, where method='exponential' is refused), without the motor,
    for the modal model and for configuration-dependent matrices; the main job's source text names
    the integrator that ran."""
    from dataclasses import replace

    from motorlink.analysis.design_response import time_method
    from motorlink.analysis.main_job.time_response import SOURCES
    from motorlink.design import EccentricitySpec, paper_design

    d = paper_design("1-links")
    eccentric = d.with_(motor=replace(d.motor, eccentricity=EccentricitySpec(static=25e-6, dynamic=10e-6)))
    unbalanced = d.with_(motor=replace(d.motor, unbalance=1e-6))
    assert time_method(d) == time_method("paper-1links") == "exponential"
    assert time_method(eccentric) == time_method(unbalanced) == "cvodes"
    assert time_method(d, include_motor=False) == time_method(d, model="modal") == "cvodes"
    assert time_method(d, matrices="configuration") == "cvodes"
    with pytest.raises(dr.DesignError, match="air-gap path"):
        dr.simulate_design(eccentric, duration=0.01, method="exponential")
    assert "exponential" in SOURCES["exponential"] and "CVODES" in SOURCES["cvodes"]
