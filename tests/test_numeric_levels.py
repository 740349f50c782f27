"""Sparse (level) linear algebra and cheap stability give the same results as the dense methods
(issue 15): branches, special points, stability verdicts and multipliers; peaks of every coordinate."""
from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.sparse as sps

import motorlink.numeric as mn
from motorlink.cli import main
from motorlink.numeric.levels import (
    LevelProjection,
    LevelSolver,
    batched_block_tridiagonal_solve,
    state_levels,
)


def _random_block_tridiagonal(rng, sizes):
    st = np.concatenate([[0], np.cumsum(sizes)])
    n = st[-1]
    A = np.zeros((n, n))
    for i in range(len(sizes)):
        for j in (i - 1, i, i + 1):
            if 0 <= j < len(sizes):
                blk = rng.standard_normal((sizes[i], sizes[j]))
                blk[rng.random(blk.shape) < 0.5] = 0.0
                A[st[i]:st[i + 1], st[j]:st[j + 1]] = blk + (4 * np.eye(sizes[i]) if i == j else 0)
    lev = np.repeat(np.arange(len(sizes)), sizes)
    return A, lev


@pytest.mark.parametrize("singular", [False, True])
def test_level_solver_against_dense_lapack(singular):
    """Block LU of a bordered block-tridiagonal system vs numpy's dense solve (reference), with the
    levels shuffled; ``singular``: J has a null vector (a fold), the bordered matrix is regular."""
    rng = np.random.default_rng(3)
    A, lev = _random_block_tridiagonal(rng, [3, 5, 4, 6])
    n = A.shape[0]
    if singular:  # the last Schur complement S loses rank one, as J at a fold (block structure kept)
        S = np.linalg.inv(np.linalg.inv(A)[-6:, -6:])
        u = rng.standard_normal(6)
        A[-6:, -6:] -= S @ np.outer(u, u) / (u @ u)
        assert np.linalg.matrix_rank(A) == n - 1
    perm = rng.permutation(n)
    Ap = A[np.ix_(perm, perm)]
    c = rng.standard_normal(n)
    r = rng.standard_normal(n + 1)
    rows, cols = np.nonzero(np.column_stack([Ap, c]))
    ls = LevelSolver(rows, cols, n, lev[perm], lev[perm])
    ls.set_values(np.column_stack([Ap, c])[rows, cols])
    b = rng.standard_normal((n, 2))
    phi = rng.standard_normal(2)
    x = ls.solve_bordered(b, r, r[-1], phi)
    K = np.vstack([np.column_stack([Ap, c]), r[None, :]])
    ref = np.linalg.solve(K, np.vstack([b, phi[None, :]]))
    assert np.allclose(x, ref, rtol=1e-10, atol=1e-10)
    assert ls.residual_ratio(x, b) < 1e-13
    if not singular:
        ls.factor()
        assert np.allclose(ls.solve(b), np.linalg.solve(Ap, b), rtol=1e-10, atol=1e-10)


def test_batched_block_tridiagonal_against_dense():
    rng = np.random.default_rng(5)
    sizes = [2, 3, 2]
    As, rhs = [], rng.standard_normal((4, 7, 3))
    for _ in range(4):
        As.append(_random_block_tridiagonal(rng, sizes)[0])
    A = np.array(As)
    st = np.concatenate([[0], np.cumsum(sizes)])
    blk = lambda i, j: A[:, st[i]:st[i + 1], st[j]:st[j + 1]] if 0 <= j < 3 else np.zeros((4, sizes[i], 0))
    xs = batched_block_tridiagonal_solve([blk(i, i) for i in range(3)], [blk(i, i - 1) for i in range(3)],
                                         [blk(i, i + 1) for i in range(3)], [rhs[:, st[i]:st[i + 1]] for i in range(3)])
    assert np.allclose(np.concatenate(xs, axis=1), np.linalg.solve(A, rhs), rtol=1e-11, atol=1e-11)


def test_state_levels_of_a_chain_pair_coordinates_with_velocities():
    """x = [q_0..q_{n-1}, v_0..v_{n-1}] of a chain: level k holds (q_k, v_k) (q' = v alone would be
    a singular diagonal block: the derivative operator on periodic functions)."""
    n = 6
    P = np.zeros((2 * n, 2 * n))
    P[:n, n:] = np.eye(n)
    for i in range(n):
        for j in (i - 1, i, i + 1):
            if 0 <= j < n:
                P[n + i, j] = P[n + i, n + j] = 1
    lev = state_levels(sps.csr_matrix(P))
    assert np.array_equal(lev[:n], lev[n:])
    assert sorted(lev[:n]) == list(range(n)) and abs(int(lev[0]) - int(lev[n - 1])) == n - 1


def _same_branch(a, b, tol=1e-8):
    assert len(a) == len(b)
    assert np.allclose(a.parameter, b.parameter, atol=tol)
    assert np.allclose(a.first_harmonic, b.first_harmonic, rtol=tol, atol=tol)
    assert np.array_equal(a.stable, b.stable)
    assert [s.kind for s in a.special_points] == [s.kind for s in b.special_points]
    assert np.allclose([s.parameter for s in a.special_points], [s.parameter for s in b.special_points], atol=tol)


def test_collocation_levels_branch_equals_the_dense_condensation():
    """An 8-DOF chain FRC (folds, Neimark-Sacker points, unstable segments) by the level solver and by
    the previous dense condensation: same points, special points, verdicts and multipliers."""
    pr = mn.chain_example(8, Omega=0.8)
    o = mn.ContinuationOptions(step=0.05, max_step=0.2, max_points=100, accuracy_check=False)
    res = {}
    for ls in ("condensed", "levels"):
        co = mn.CollocationOptions(intervals=10, degree=4, linear_solver=ls)
        res[ls] = mn.frequency_response(pr, "Omega", (0.8, 1.3), collocation=co, options=o, coordinate=(7, 0))
    dense, lev = res["condensed"], res["levels"]
    assert lev.discretization.levels is not None and lev.discretization._interval_levels is not None
    assert dense.discretization.levels is None and dense.discretization._interval_levels is None
    assert getattr(lev.discretization, "level_fallbacks", 0) == 0
    _same_branch(dense, lev)
    assert dense.special_points and (~dense.stable).any()
    m_d, m_l = (np.sort(np.abs(f.multipliers), axis=1) for f in (dense, lev))
    assert np.allclose(m_d, m_l, atol=1e-7)


def test_harmonic_balance_levels_branch_equals_sparse_lu():
    """HB Newton steps by the level solver vs CasADi's sparse LU (Hill stability in both)."""
    pr = mn.chain_example(8, Omega=0.8)
    o = mn.ContinuationOptions(step=0.05, max_step=0.2, max_points=60, accuracy_check=False)
    res = [mn.frequency_response(pr, "Omega", (0.8, 1.4), method="harmonic_balance", options=o,
                                 harmonic_balance=mn.HarmonicBalanceOptions(harmonics=5, linear_solver=ls, stability="hill"))
           for ls in ("sparse", "levels")]
    assert res[1].discretization.levels is not None and res[0].discretization.levels is None
    _same_branch(*res, tol=1e-9)
    assert np.allclose(res[0].multipliers, res[1].multipliers, atol=1e-8)


def test_variational_multipliers_against_collocation_reference():
    """Multipliers of HB orbits (H = 9) from the variational monodromy vs an independent collocation
    of the same problem (degree 5, 30 intervals, dense condensation) at the same frequency: all
    moduli within 1e-5, same verdict."""
    pr = mn.chain_example(8, Omega=0.8)
    hb = mn.HarmonicBalanceOptions(harmonics=9, linear_solver="levels")
    ref_opts = mn.CollocationOptions(intervals=30, degree=5, linear_solver="condensed")
    for Om in (0.85, 1.2):
        orb = mn.solve_orbit(pr, method="harmonic_balance", params={"Omega": Om}, harmonic_balance=hb)
        ref = mn.solve_orbit(pr, params={"Omega": Om}, guess=orb, collocation=ref_opts)
        assert np.allclose(np.sort(np.abs(orb.multipliers)), np.sort(np.abs(ref.multipliers)), atol=1e-5)
        assert orb.stable == ref.stable
    assert mn.make_discretization(pr, "Omega", method="harmonic_balance", harmonic_balance=hb).variational


@pytest.mark.slow
def test_variational_stability_finds_the_period_doubling_hill_misses():
    """Along an 8-DOF chain branch (H = 9) a real multiplier crosses -1 at Omega ~ 1.221 (period
    doubling, confirmed by the collocation reference on both sides); Hill's method (H = 9 and 15)
    misses it (measured, docs/validation.md), the variational monodromy finds it; elsewhere the
    verdicts agree with the collocation reference."""
    pr = mn.chain_example(8, Omega=0.8)
    o = mn.ContinuationOptions(step=0.05, max_step=0.2, max_points=120, accuracy_check=False)
    frc = mn.frequency_response(pr, "Omega", (0.8, 1.4), method="harmonic_balance", options=o,
                                harmonic_balance=mn.HarmonicBalanceOptions(harmonics=9, linear_solver="levels"))
    ref_opts = mn.CollocationOptions(intervals=30, degree=5, linear_solver="condensed")
    for i in range(0, len(frc), 15):
        ref = mn.solve_orbit(pr, params={"Omega": float(frc.parameter[i])}, guess=frc.orbit(i), collocation=ref_opts)
        assert np.allclose(np.sort(np.abs(frc.multipliers[i]))[-4:], np.sort(np.abs(ref.multipliers))[-4:], atol=1e-5)
        assert bool(frc.stable[i]) == ref.stable
    pd = frc.points_of("period_doubling")
    assert len(pd) == 1 and 1.21 < pd[0].parameter < 1.23
    for side, beyond in ((-0.003, False), (0.003, True)):
        ref = mn.solve_orbit(pr, params={"Omega": pd[0].parameter + side}, guess=frc.orbit(pd[0].index),
                             collocation=ref_opts)
        real = ref.multipliers.real[np.abs(ref.multipliers.imag) < 1e-9]
        assert (np.min(real) < -1) == beyond


def test_peaks_of_every_requested_coordinate(capsys):
    """Each requested coordinate gets its own located peak: a zero of its amplitude slope, above the
    neighbouring branch points (the discrete maximum of the curve is the independent check)."""
    pr = mn.chain_example(4, Omega=0.3, forcing=(0.02,))
    frc = mn.frequency_response(pr, "Omega", (0.3, 0.9), coordinate=(0, 3, 5),
                                collocation=mn.CollocationOptions(intervals=10, degree=4))
    peaks = frc.peaks()
    assert set(peaks) == {"q0", "q3", "q1_dot"}
    for name, c in (("q0", 0), ("q3", 3), ("q1_dot", 5)):
        assert peaks[name], name
        for s in peaks[name]:
            i = s.index
            a = frc.first_harmonic[:, c]
            assert s.coordinate == c
            assert a[i] >= a[i - 1] - 1e-12 and a[i] >= a[i + 1] - 1e-12
            t = frc.discretization.amplitude_slope(s.solution, s.tangent, c)
            assert abs(t) < 1e-6 * max(1.0, a[i])
    big = max(peaks["q3"], key=lambda s: s.first_harmonic[3])
    assert big.first_harmonic[3] == pytest.approx(frc.first_harmonic[:, 3].max(), rel=1e-12)
    rc = main(["frc", "duffing", "--parameter", "Omega", "--range", "0.5:1.6", "--coordinate", "q", "q_dot", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and {p["state"] for p in d["special_points"] if p["kind"] == "peak"} == {"q", "q_dot"}
    assert main(["frc", "duffing", "--parameter", "Omega", "--range", "0.5:1.6", "--coordinate", "z"]) == 1
    assert "not a state" in capsys.readouterr().err


def _grid_problem(rows=3, cols=4):
    """Masses on a rows x cols grid, springs to the four neighbours (and the ground at one corner),
    cubic spring to the ground at every mass: the state levels (anti-diagonals of the grid) have
    1, 2, 3, 3, 2, 1 coordinates, so the padded level gathering of the transfer matrices is used."""
    n = rows * cols
    K = np.zeros((n, n))
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            for j in ([i + 1] if c + 1 < cols else []) + ([i + cols] if r + 1 < rows else []):
                K[i, i] += 1.0
                K[j, j] += 1.0
                K[i, j] -= 1.0
                K[j, i] -= 1.0
    K[0, 0] += 1.0
    F = np.zeros(n)
    F[-1] = 0.05
    return mn.PeriodicProblem.from_second_order(
        np.eye(n), 0.02 * K + 0.01 * np.eye(n), K, nonlinear=lambda q, v, t, p: [p["kappa"] * q[i] ** 3 for i in range(n)],
        forcing=[(1.0, F, np.zeros(n))], parametric=[(2.0, 0.1 * K, np.zeros((n, n)))],
        params={"Omega": 0.7, "kappa": 0.2}, frequency="Omega")


@pytest.mark.parametrize("make", [lambda: mn.chain_example(8, Omega=0.8), _grid_problem])
def test_level_transfer_matrices_equal_the_dense_interval_solves(make):
    """Monodromy and stage sensitivities by the (padded, gathered) level elimination of the interval
    matrices against dense solves of the same d nx systems (linear_solver = "condensed")."""
    pr = make()
    lev = mn.make_discretization(pr, "Omega", collocation=mn.CollocationOptions(intervals=6))
    dense = mn.make_discretization(pr, "Omega", collocation=mn.CollocationOptions(intervals=6, linear_solver="condensed"))
    assert lev._interval_levels is not None and dense._interval_levels is None
    if make is _grid_problem:
        assert [g.size for g in lev._interval_levels] == [2, 4, 6, 6, 4, 2]  # padded to 6
    w, _ = dense.solve_fixed(dense.initial_guess(0.7))
    Y1, P1 = lev.transfer_matrices(w)
    Y2, P2 = dense.transfer_matrices(w)
    np.testing.assert_allclose(Y1, Y2, rtol=0, atol=1e-12 * np.max(np.abs(Y2)))
    np.testing.assert_allclose(P1, P2, rtol=0, atol=1e-12 * np.max(np.abs(P2)))
    np.testing.assert_allclose(np.sort_complex(lev.multipliers(w)), np.sort_complex(dense.multipliers(w)), atol=1e-11)


@pytest.mark.parametrize("seed", [0, 1])
def test_level_projection_against_dense_lapack(seed):
    """proj @ (A^{-1} diag(rhs, .., rhs)) per level, for a batch of block-tridiagonal A with sparse
    coupling blocks (random nonzero columns, contiguous, strided or scattered), against numpy's
    dense solve of the assembled systems (reference)."""
    rng = np.random.default_rng(seed)
    B, L, k, r, q = 3, 6, 6, 2, 2
    D = rng.standard_normal((B, L, k, k)) + 4 * np.eye(k)
    A = np.zeros((B, L * k, L * k))
    for lv in range(L):
        A[:, lv * k:(lv + 1) * k, lv * k:(lv + 1) * k] = D[:, lv]
    lower_cols, upper_cols, lower, upper = [None], [], [None], []
    for lv in range(L - 1):
        uc = np.sort(rng.choice(k, rng.integers(1, 4), replace=False)) if lv % 2 else np.arange(0, k, 2)
        lc = np.sort(rng.choice(k, rng.integers(1, 5), replace=False))
        Uv, Lv = rng.standard_normal((B, k, uc.size)), rng.standard_normal((B, k, lc.size))
        A[:, lv * k:(lv + 1) * k, (lv + 1) * k + uc] = Uv
        A[:, (lv + 1) * k:(lv + 2) * k, lv * k + lc] = Lv
        upper_cols.append(uc)
        upper.append(Uv)
        lower_cols.append(lc)
        lower.append(Lv)
    upper_cols.append(None)
    upper.append(None)
    rhs, proj = rng.standard_normal((k, r)), rng.standard_normal((q, k))
    X = np.linalg.solve(A, np.broadcast_to(np.kron(np.eye(L), rhs), (B, L * k, L * r)))
    ref = np.stack([proj @ X[:, lv * k:(lv + 1) * k] for lv in range(L)], axis=1)
    lp = LevelProjection(L, k, lower_cols, upper_cols, rhs, proj)
    W = [np.concatenate([np.broadcast_to(rhs, (B, k, r))] + [-b for b in (lower[lv], upper[lv]) if b is not None], axis=2)
         for lv in range(L)]
    assert [w.shape[2] for w in W] == lp.widths
    template, st = lp.operand_template(), np.concatenate([[0], np.cumsum(k * np.array(lp.widths))])
    for lv in range(L):
        np.testing.assert_array_equal(template[st[lv]:st[lv + 1]].reshape(k, -1)[:, :r], rhs)
    out = lp(D, W)
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))


def _variational_orbit(N: int, Omega: float):
    """The HB orbit (H = 3) of the N-chain at Omega and its samples on the variational collocation."""
    pr = mn.chain_example(N, Omega=0.3)
    hb = mn.make_discretization(pr, "Omega", method="harmonic_balance", harmonic_balance=mn.HarmonicBalanceOptions(harmonics=3))
    w, _ = hb.solve_fixed(hb.initial_guess(Omega))
    co, wc = hb._variational_point(w)
    return hb, w, co.build(), wc


@pytest.mark.parametrize("N, Omega", [(10, 0.9), (24, 0.3)])
def test_level_monodromy_equals_the_dense_condensation(N, Omega):
    """The transfer matrices of sparse systems computed alone (end values through the level
    elimination, :meth:`_transfer_phi_levels`) and the monodromy and multipliers from them, against
    straightforward dense solves of the d nx interval matrices (the previous dense path) on the HB
    orbits of the chain (variational collocation, 24 x 4): equal to 1e-10."""
    hb, w, co, wc = _variational_orbit(N, Omega)
    assert co._interval_levels is not None and co._mono is None
    _, P_dense = co._transfer_dense(*co._stage_jacobians(wc))
    P_lev = co._transfer_phi_levels(wc)
    np.testing.assert_allclose(P_lev, P_dense, rtol=0, atol=1e-10 * np.max(np.abs(P_dense)))
    M = np.eye(co.nx)
    for P in P_dense:
        M = P @ M
    np.testing.assert_allclose(co.monodromy(wc), M, rtol=0, atol=1e-10 * np.max(np.abs(M)))
    ref = np.sort_complex(np.linalg.eigvals(M))
    np.testing.assert_allclose(np.sort_complex(hb.variational_multipliers(w)), ref, rtol=0, atol=1e-10)
    assert getattr(co, "transfer_fallbacks", 0) == 0


@pytest.mark.parametrize("make", [lambda: mn.duffing_example(), lambda: mn.mathieu_example(damping=0.05, alpha=0.1)])
def test_monodromy_without_levels_is_the_dense_condensation(make):
    """Problems without state levels (a Duffing oscillator, a damped Mathieu equation) keep their
    monodromy path: equal to the product of dense interval condensations to 1e-10."""
    pr = make()
    co = mn.make_discretization(pr, pr.frequency, collocation=mn.CollocationOptions(intervals=12, degree=4)).build()
    assert co._interval_levels is None
    w, _ = co.solve_fixed(co.initial_guess(float(pr.param_vector()[pr.index(pr.frequency)])))
    _, Phi = co._transfer_dense(*co._stage_jacobians(w))
    M = np.eye(co.nx)
    for P in Phi:
        M = P @ M
    np.testing.assert_allclose(co.monodromy(w), M, rtol=0, atol=1e-10 * np.max(np.abs(M)))


def _hb_case(case: str):
    """(problem, parameter, params, HB options, Omega) of the three monodromy paths."""
    if case == "chain":  # state levels: the level transfer matrices
        return mn.chain_example(24, Omega=0.3), "Omega", None, mn.HarmonicBalanceOptions(harmonics=3), 0.6
    if case == "duffing":  # d nx <= 64: the one-call CasADi monodromy
        pr = mn.duffing_example()
        om = float(pr.param_vector()[pr.index(pr.frequency)])
        return pr, pr.frequency, None, mn.HarmonicBalanceOptions(harmonics=5, stability="variational"), om
    # 9 coupled modes of paper-1links (18 dense states, no levels): dense interval solves
    from motorlink.analysis.design_equations import EPSILON_TERMS
    from motorlink.analysis.design_response import paper_case_setup

    terms = tuple(t for t in EPSILON_TERMS if t not in ("magnetic_parametric", "rotor_parametric"))
    su = paper_case_setup("paper-1links", "6*Omega1 - omega1", modes=tuple(range(1, 10)), epsilon_terms=terms,
                          harmonics=6)
    hb = mn.HarmonicBalanceOptions(harmonics=su.harmonics, stability_intervals=24)
    return su.problem, "Omega1", su.params, hb, 0.5 * sum(su.omega_range)


@pytest.mark.parametrize("case", ["chain", "duffing", "linkage"])
def test_variational_collocation_builds_its_monodromy_only(case):
    """The HB variational collocation is built for its monodromy alone (no Newton Functions: on the
    12-mode Eq. 36 of paper-1links the full build of its 112-interval collocation spent 14 s on a
    residual Jacobian that is never used); its monodromy equals, bit for bit, that of the same
    collocation fully built, on each path: level transfer matrices (24-mass chain), the one-call
    CasADi monodromy (Duffing, d nx = 8) and dense interval solves (9 modes, 18 dense states)."""
    from dataclasses import replace

    from motorlink.numeric.collocation import CollocationDiscretization

    pr, par, params, opts, om = _hb_case(case)
    hb = mn.make_discretization(pr, par, method="harmonic_balance", harmonic_balance=opts, params=params)
    w, _ = hb.solve_fixed(hb.initial_guess(om))
    mu = hb.multipliers(w)
    co, wc = hb._variational_point(w)
    assert not co._built and not hasattr(co, "jac_res")
    full = CollocationDiscretization(pr, par, params=dict(zip(pr.param_names, hb.p_base)),
                                     options=replace(co.options)).build()
    path = {"chain": co._interval_levels is not None, "duffing": co._mono is not None,
            "linkage": co._interval_levels is None and co._mono is None}
    assert path[case]
    assert np.array_equal(co.monodromy(wc), full.monodromy(wc))
    assert np.array_equal(mu, full.multipliers(wc))
    assert hb.variational_collocation() is co  # kept, shared by the copies
