"""What drives the modes of Eq. (36), as the resonance ranking needs it (:class:`ModalForcing`).

The modal forces ``|F0Dk|`` of Eq. (32), the natural frequencies, damping ratios and the
magnetic lines of a modal system; :meth:`ModalForcing.strength` gives the modal force that
carries a frequency factor of Eq. (37) (:mod:`.frequency_factors`) onto a mode, from which
:mod:`.resonance` builds the risk score of a condition.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..errors import DesignError

if TYPE_CHECKING:
    from ..model.modal import ModalSystem

__all__ = ["ModalForcing"]


@dataclass(frozen=True)
class ModalForcing:
    """What drives the modes in Eq. (36): the numbers the risk ranking needs.

    Attributes
    ----------
    F0D_amplitude : ndarray, shape (N, n)
        ``|F0Dk|`` of mode r (Eq. 32), k = 1..N.
    omega : ndarray, shape (n,)
        Natural frequencies [rad/s] of the modal system.
    xi : ndarray, shape (n,)
        Modal damping ratios.
    crank_speed : float
        ``Omega1`` [rad/s] (the harmonics are at ``k*Omega1``).
    K01 : ndarray, shape (3, n, n)
        ``K011, K012, K013`` (Eq. 33, 36).
    K0eps : ndarray, shape (3, n, n)
        ``K0eps1..3`` (Eq. 36).
    b : ndarray, shape (n,)
        ``phi^T M U_eps`` (the factor of the quadratic rotor terms).
    lines : tuple of (a, n)
        Imposed forcing lines at ``a*omega0 + n*Omega1`` (``Omega0 = 2 omega0``; the eccentricity and
        unbalance of the magnetic path), empty without them.
    line_amplitudes : ndarray, shape (L, n), or None
        Their modal amplitudes ``|F|``.
    """

    F0D_amplitude: np.ndarray
    omega: np.ndarray
    xi: np.ndarray
    crank_speed: float
    K01: np.ndarray
    K0eps: np.ndarray
    b: np.ndarray
    lines: tuple = ()
    line_amplitudes: np.ndarray | None = None

    @classmethod
    def from_modal(cls, modal: ModalSystem) -> ModalForcing:
        """From a :class:`motorlink.model.modal.ModalSystem` (read by attribute names only)."""
        lines = tuple(tuple(x) for x in (getattr(modal, "magnetic_lines", ()) or ()))
        amps = getattr(modal, "magnetic_F0D", None)
        return cls(np.abs(np.asarray(modal.F0D)), np.asarray(modal.omega, float), np.asarray(modal.xi, float),
                   float(modal.crank_speed), np.asarray(modal.K01, float), np.asarray(modal.K0eps, float),
                   np.asarray(modal.phiT_M_Ueps, float), lines, None if amps is None else np.abs(np.asarray(amps)))

    def line_strength(self, c0: int, c1: int, j: int) -> float:
        """``|F|`` on mode ``j`` of the imposed line at ``c0 Omega0 + c1 Omega1`` (0 if none)."""
        if self.line_amplitudes is None:
            return 0.0
        want = {(2 * c0, c1), (-2 * c0, -c1)}
        return float(sum(self.line_amplitudes[i, j] for i, ln in enumerate(self.lines) if tuple(ln) in want))

    @property
    def n_modes(self) -> int:
        """Number of modes (length of ``omega``)."""
        return int(self.omega.shape[0])

    def forced_amplitudes(self) -> np.ndarray:
        """``eta_rk = |F0Dk,r| / |omega_r^2 - (k Omega1)^2 + 2 i xi_r omega_r k Omega1|``, shape (n, N):
        the linear steady response of each mode to each harmonic."""
        k = np.arange(1, self.F0D_amplitude.shape[0] + 1)
        w, W = self.omega[:, None], k[None, :] * self.crank_speed
        den = np.abs(w ** 2 - W ** 2 + 2j * self.xi[:, None] * w * W)
        return self.F0D_amplitude.T / den

    def strength(self, factor_coefficients: Sequence[int], j: int) -> tuple[float, str]:
        """Modal force ``S`` on mode ``j`` (0-based) of the term of Eq. (36) that carries the factor.

        A factor ``c0 Omega0 + c1 Omega1 + sum b_r omega_r`` comes from (:mod:`.frequency_factors`)
        the harmonic ``F0Dk`` (``c0 = 0``, no ``omega``: ``S = |F0D_{|c1|},j|``); a magnetic parametric
        term ``K012/K013`` (``|c0| = 1``) times one modal coordinate; or a quadratic rotor term
        ``b_j eta^T Q eta`` (``Q = K0eps1``, with ``Omega0``: ``K0eps2/3``) times two. Each
        coordinate enters with its linear amplitude: the forced ``eta_rk`` at ``k Omega1``, or,
        for a free oscillation at ``omega_r``, the largest forced amplitude of mode r.
        """
        c = [int(x) for x in factor_coefficients]
        mag = self.line_strength(c[0], c[1], j) if not any(c[2:]) else 0.0
        if mag > 0.0:  # a forcing line of the magnetic path at this factor (eccentricity, unbalance)
            S, term = self._strength(c, j)
            return (S + mag, "eccentricity/unbalance line (magnetic path)" if mag >= S else term)
        return self._strength(c, j)

    def _strength(self, c: list[int], j: int) -> tuple[float, str]:
        c0, m, bw = abs(c[0]), abs(c[1]), c[2:]
        n = self.n_modes
        if len(bw) > n or j >= n:
            raise DesignError(f"forcing: {n} modes given, the relation needs {max(len(bw), j + 1)}")
        R = [r for r, x in enumerate(bw) for _ in range(abs(x))]
        eta = self.forced_amplitudes()
        N = eta.shape[1]
        a_ref = eta.max(axis=1)
        sym = lambda A: 0.5 * (A + A.T)  # noqa: E731

        def quad(Q: np.ndarray) -> float:
            Q = np.abs(Q)
            if len(R) == 2 and m == 0:
                r, i = R
                return float(Q[r, i] * a_ref[r] * a_ref[i] * (0.5 if r == i else 1.0))
            if len(R) == 1 and 1 <= m <= N:
                r = R[0]
                return float(np.sum(Q[r, :] * eta[:, m - 1]) * a_ref[r])
            if len(R) == 0:
                tot = 0.0
                for k in range(1, N + 1):
                    for p in range(1, N + 1):
                        if k + p == m or abs(k - p) == m:
                            tot += 0.5 * float(eta[:, k - 1] @ Q @ eta[:, p - 1])
                return tot
            return 0.0

        if c0 == 0:
            if not R and 1 <= m <= N:
                return float(self.F0D_amplitude[m - 1, j]), "F0Dk (Eq. 32)"
            qd = abs(float(self.b[j])) * quad(sym(self.K0eps[0]))
            if not R and m > N and qd == 0.0:
                return 0.0, f"none: k = {m} > N = {N} harmonics of Eq. (32), no quadratic term"
            return qd, "b_j eta^T K0eps1 eta (Eq. 36)"
        Kp = np.hypot(self.K01[1], self.K01[2])
        lin = 0.0
        if len(R) == 1 and m == 0:
            lin = 0.5 * float(Kp[j, R[0]] * a_ref[R[0]])
        elif not R and 1 <= m <= N:
            lin = 0.5 * float(Kp[j, :] @ eta[:, m - 1])
        Qp = np.hypot(sym(self.K0eps[1]), sym(self.K0eps[2]))
        qd = 0.5 * abs(float(self.b[j])) * quad(Qp)
        term = "K012/K013 cos/sin Omega0 t (Eq. 33)" if lin >= qd else "b_j eta^T K0eps2/3 eta cos/sin Omega0 t"
        return lin + qd, term
