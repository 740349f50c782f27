"""Stability of quasi-periodic tori: Hill's method on the 2-D Fourier basis, and Lyapunov exponents.

**Hill's method (default, used on every continuation point).**  A perturbation of the torus
``x(t) = X(Omega t)`` obeys ``y' = J(Omega t) y`` with ``J = df/dx`` on the torus.  Solutions of the
form ``y = e^{lambda t} p(Omega t)`` turn it into the eigenproblem of the Hill matrix
``H = -dR/dc`` (the 2-D harmonic-balance Jacobian, :class:`~.quasi_periodic.TorusHarmonicBalance`).
Each true exponent appears in the truncated spectrum with every shift ``lambda - i k . Omega``
(eigenfunction ``e^{i k . theta} p``).  For ONE frequency the copies are told apart by the smallest
``|Im|`` (:func:`motorlink.numeric.floquet.hill_multipliers`), but for two incommensurate
frequencies the shifts ``k . Omega`` are dense: sorting by the imaginary part fails.  Instead the
eigenvalues are sorted by the WEIGHT of their eigenvectors on the central harmonic
(``|p_00|^2`` over the Parseval norm, Lazarus & Thomas 2010 for one frequency; Guillot et al.
2020 for tori): the copy whose eigenfunction is centred on k = 0 is the exponent.  Copies of an
already chosen exponent are skipped, so that ``nx`` distinct exponents are kept: same real part,
imaginary parts differing by ``k . Omega`` where k is the shift between the spectral centroids of
the two eigenvectors (near a resonance the central copies come in such pairs: a real exponent
``lambda`` has the eigenfunction ``e^{i theta_0} u + c.c.``, so ``lambda -+ i Omega_0`` both
carry half their weight on k = 0).  The real parts are the Lyapunov exponents
of the torus; the imaginary parts are defined only modulo the lattice ``k . Omega``.

Check built in: ``sum Re lambda_j = <tr J>`` (the torus average of the divergence, Liouville's
formula on the torus) holds exactly for the true exponents; its defect is returned as
:attr:`TorusExponents.trace_defect` and is the error estimate of the stability result (a wrong
selection shows there at once).

**Lyapunov exponents from time integration** (:func:`lyapunov_exponents`): the variational
equation integrated with the state by CVODES, Gram-Schmidt (QR) re-orthonormalisation at fixed
intervals (Benettin et al. 1980).  Independent of harmonic balance, converging only like 1/T;
used as the cross-check of Hill's method in the tests.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg as sla

from motorlink.errors import ConvergenceError, DesignError

__all__ = ["TorusExponents", "torus_exponents", "lyapunov_exponents", "LyapunovResult", "COPY_TOLERANCES"]


@dataclass(frozen=True)
class TorusExponents:
    """Floquet exponents of a torus by Hill's method on the 2-D basis.

    Attributes
    ----------
    exponents : ndarray (nx,) complex
        Largest real part first.
    central_weight : ndarray (nx,)
        Weight of each chosen eigenvector on the central harmonic (1: a constant eigenfunction).
    margin : float
        Smallest chosen weight minus the largest weight of an eigenvalue left out that is not a
        copy of a chosen one (> 0: an unambiguous selection).
    trace_defect : float
        ``|sum Re lambda - <tr J>|``: error estimate (exactly 0 for the true exponents).
    """

    exponents: np.ndarray
    central_weight: np.ndarray
    margin: float
    trace_defect: float

    @property
    def max_real(self) -> float:
        """Largest real part of the exponents."""
        return float(np.max(self.exponents.real))

    @property
    def stable(self) -> bool:
        """True when every exponent has a negative real part."""
        return self.max_real < 0

    @property
    def unstable_count(self) -> int:
        """Number of exponents with a positive real part."""
        return int(np.sum(self.exponents.real > 0))


def _spectral_weights(V: np.ndarray, hb) -> tuple[np.ndarray, np.ndarray]:
    """Central-harmonic weight and spectral centroid (in k) of each eigenvector (columns of V).

    V has coefficient-major rows (``c_00``, then ``a_k, b_k``); in complex exponentials the weight
    of ``e^{+i k theta}`` is ``|a - i b|^2 / 4`` and that of ``e^{-i k theta}`` is ``|a + i b|^2 / 4``
    (Parseval); ``c_00`` has weight ``|c_00|^2``.
    """
    K, nx = hb.K, hb.nx
    Vr = V.reshape(K, nx, -1)
    a, b = Vr[1::2], Vr[2::2]
    wp = (np.abs(a - 1j * b) ** 2).sum(axis=1) / 4  # (nk-1, nev) weight at +k
    wm = (np.abs(a + 1j * b) ** 2).sum(axis=1) / 4  # at -k
    w0 = (np.abs(Vr[0]) ** 2).sum(axis=0)
    total = np.maximum(w0 + wp.sum(axis=0) + wm.sum(axis=0), 1e-300)
    k = hb.idx[1:].astype(float)  # (nk-1, 2)
    centroid = (k.T @ (wp - wm)) / total  # (2, nev)
    return w0 / total, centroid.T


def _is_copy(z: complex, cz: np.ndarray, chosen: list, Om: np.ndarray, tol: float) -> bool:
    """z (eigenvector centroid cz) is ``w - i k . Omega`` of a chosen (w, cw), k = round(cz - cw).

    (The eigenfunction ``e^{i k theta} p`` of the Hill matrix belongs to the eigenvalue ``lambda - i k . Omega``
    when p belongs to lambda: ``y = e^{lambda t} p(Omega t)`` is unchanged.)
    """
    for w, cw in chosen:
        k = np.rint(cz - cw)
        if abs(z.real - w.real) <= tol and abs((z.imag - w.imag) + float(k @ Om)) <= tol:
            return True
    return False


#: Copy tolerances tried in turn by :func:`torus_exponents` (relative; the first whose selection
#: satisfies the trace identity wins, else the one with the smallest defect).
COPY_TOLERANCES = (1e-7, 1e-5, 1e-3, 1e-2)


def _select(ev, w, cen, order, Om, nx, tol_rel):
    chosen: list = []
    cw: list[float] = []
    left_out = -np.inf
    for i in order:
        z = complex(ev[i])
        tol = tol_rel * (1.0 + abs(z) + float(np.max(np.abs(Om))))
        if _is_copy(z, cen[i], chosen, Om, tol):
            continue
        if len(chosen) < nx:
            chosen.append((z, cen[i]))
            cw.append(float(w[i]))
        else:
            left_out = float(w[i])
            break
    return np.array([z for z, _ in chosen]), np.array(cw), left_out


def torus_exponents(hb, c: np.ndarray, pv: np.ndarray, *, harmonics: int | None = None,
                    copy_tolerances: tuple[float, ...] = COPY_TOLERANCES) -> TorusExponents:
    """Floquet exponents of the torus with coefficients c (Hill's method, see module docstring).

    Parameters
    ----------
    hb : TorusHarmonicBalance
    c, pv : coefficients and parameter vector of a converged torus.
    harmonics : int, optional
        Size of the Hill basis (default: that of ``hb``).  A smaller one (the linearisation is still
        taken along the full torus) divides the eigenproblem cost by ~(H / harmonics)^6 at the price
        of the exponents' truncation error, which the trace defect reports.
    copy_tolerances : tuple of float
        An eigenvalue z is a copy ``w - i k . Omega`` of a chosen exponent w when the centroids of
        their eigenvectors' spectra differ by the integer vector k (rounded) and the real parts and
        ``Im z - Im w + k . Omega`` agree within ``tol * (1 + |z| + |Omega|)``.  k comes from the
        eigenvectors, not from a search of the dense lattice.  The tolerances are tried from the
        tightest: a tight one keeps two distinct exponents with close real parts apart (just after
        they split at a combination resonance), a looser one absorbs the truncation error of the
        copies of an under-resolved torus.  The first selection whose trace defect is below
        ``1e-8 (1 + |<tr J>|)`` is kept, else the one with the smallest defect.
    """
    hs = hb if harmonics is None else hb.reduced(harmonics)
    _, Jc = hs.jacobian(None, pv, sparse=False, states=hb.states(c))
    ev, V = sla.eig(-Jc, check_finite=False)
    w, cen = _spectral_weights(V, hs)
    order = np.argsort(-w, kind="stable")
    Om = hb.frequencies(pv)
    # Liouville on the torus: sum of the exponents = torus average of tr J
    _, J = hb.rhs_and_jacobian_on_grid(hb.states(c), pv)
    trJ = float(np.mean(np.einsum("aia->i", J)))
    best = None
    for tol in copy_tolerances:
        ex, cw_arr, left_out = _select(ev, w, cen, order, Om, hb.nx, tol)
        if ex.size < hb.nx:
            continue
        defect = abs(float(np.sum(ex.real)) - trJ)
        if best is None or defect < best[0]:
            best = (defect, ex, cw_arr, left_out)
        if defect < 1e-8 * (1 + abs(trJ)):
            break
    if best is None:
        raise ConvergenceError(f"torus_exponents: fewer than nx = {hb.nx} distinct exponents in the Hill spectrum",
                               reason="exponent selection", hint="raise harmonics")
    defect, ex, cw_arr, left_out = best
    srt = np.argsort(-ex.real, kind="stable")
    ex, cw_arr = ex[srt], cw_arr[srt]
    margin = float(np.min(cw_arr) - left_out) if np.isfinite(left_out) else float(np.min(cw_arr))
    return TorusExponents(ex, cw_arr, margin, defect)


@dataclass(frozen=True)
class LyapunovResult:
    """Lyapunov exponents from time integration (largest first) and their running estimates."""

    exponents: np.ndarray
    times: np.ndarray
    history: np.ndarray
    final_state: np.ndarray

    def spread(self, fraction: float = 0.25) -> np.ndarray:
        """max - min of the running estimate over the last ``fraction`` of the run (convergence)."""
        n = max(2, int(len(self.times) * fraction))
        h = self.history[-n:]
        return h.max(axis=0) - h.min(axis=0)


def lyapunov_exponents(problem, *, params=None, x0=None, t_transient: float = 200.0, t_total: float = 2000.0,
                       interval: float | None = None, rtol: float = 1e-9, atol: float = 1e-11) -> LyapunovResult:
    """Lyapunov spectrum of the attractor reached from ``x0`` by integrating ``x' = f(t, x, p)``.

    The state and ``nx`` tangent vectors (``Y' = df/dx Y``) are integrated by CVODES; every
    ``interval`` (default ``2 pi / max`` of the torus frequencies, else 1) the tangent vectors are
    re-orthonormalised by QR and ``log |R_ii|`` accumulated (Benettin et al. 1980).  The first
    ``t_transient`` is integrated without accumulation (the tangent vectors are still aligned).

    Returns
    -------
    LyapunovResult
    """
    nx = problem.nx
    pv = problem.param_vector(params)
    if not (np.isfinite(t_total) and t_total > 0 and np.isfinite(t_transient) and t_transient >= 0):
        raise DesignError(f"lyapunov_exponents: t_total = {t_total!r} must be > 0 and t_transient = "
                          f"{t_transient!r} >= 0")
    if interval is None:
        fr = [pv[problem.index(n)] for n in getattr(problem, "torus_frequencies", ())] or \
             ([pv[problem.index(problem.frequency)]] if problem.frequency else [])
        interval = 2 * np.pi / max(fr) if fr else 1.0
    if not (np.isfinite(interval) and interval > 0):
        raise DesignError(f"lyapunov_exponents: interval = {interval!r}: must be > 0")
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", nx)
    Y = ca.SX.sym("Y", nx, nx)
    p = ca.SX.sym("p", pv.size)
    t0 = ca.SX.sym("t0")
    f = problem.rhs(t0 + t, x, p)
    Jx = ca.jacobian(f, x)
    ode = ca.vertcat(f, ca.vec(ca.mtimes(Jx, Y)))
    dae = {"t": t, "x": ca.vertcat(x, ca.vec(Y)), "p": ca.vertcat(p, t0), "ode": ode}
    F = ca.integrator("lyap", "cvodes", dae, 0.0, float(interval),
                      {"abstol": atol, "reltol": rtol, "max_num_steps": 200000})
    xs = np.zeros(nx) if x0 is None else np.asarray(x0, dtype=float).ravel()
    if xs.size != nx:
        raise DesignError(f"lyapunov_exponents: x0 has {xs.size} entries; expected {nx}")
    Q = np.eye(nx)
    tc = 0.0
    n_tr = int(np.ceil(t_transient / interval))
    n_run = int(np.ceil(t_total / interval))
    acc = np.zeros(nx)
    times, hist = [], []
    for k in range(n_tr + n_run):
        try:
            out = np.asarray(F(x0=np.concatenate([xs, Q.ravel(order="F")]), p=np.append(pv, tc))["xf"]).ravel()
        except RuntimeError as exc:
            raise ConvergenceError(f"lyapunov_exponents: CVODES failed at t = {tc:.6g}: {exc}",
                                   reason="integrator failure") from None
        if not np.all(np.isfinite(out)):
            raise ConvergenceError(f"lyapunov_exponents: NaN/inf at t = {tc:.6g}", reason="blow-up")
        xs = out[:nx]
        Q, R = np.linalg.qr(out[nx:].reshape(nx, nx, order="F"))
        s = np.sign(np.diag(R))
        s[s == 0] = 1
        Q, R = Q * s, (R.T * s).T
        tc += interval
        if k >= n_tr:
            acc += np.log(np.abs(np.diag(R)))
            times.append(tc)
            hist.append(acc / ((k - n_tr + 1) * interval))
    hist_a = np.array(hist)
    return LyapunovResult(np.sort(hist_a[-1])[::-1], np.array(times), hist_a, xs)
