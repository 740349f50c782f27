"""Benchmark: natural frequencies of the motor–linkage system at 360 crank angles, and
the full modal reduction (Eq. 35-36), against a straightforward numpy/scipy loop.

Baseline (what a user would otherwise write): per crank angle, solve the loop closure,
rotate and scatter the (precomputed, constant) local element matrices into M, K with
numpy in Python, then ``scipy.linalg.eigh(K, M)``; for the modal reduction, the same
per-angle assembly for the 256 FFT samples of the self-excitation force.

motorlink: one mapped CasADi Function call for all angles, then a batched
Cholesky + eigh in numpy.

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_modes.py   (prints medians, ratios)
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import math  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg as sl  # noqa: E402

from motorlink.design import paper_design  # noqa: E402
from motorlink.model import MotorLinkageSystem  # noqa: E402


from _timing import median_time  # noqa: E402

class Baseline:
    """Straightforward per-angle numpy assembly + scipy.linalg.eigh."""

    def __init__(self, system: MotorLinkageSystem) -> None:
        self.s = system
        em = system.element_models
        self.local = []
        for e in system.dofmap.elements:
            pr = system.properties[e.link]
            m = np.array(em.beam.mass(e.length, pr.mass_per_length))
            k = np.array(em.beam.stiffness(e.length, pr.EA, pr.EI))
            self.local.append((e, m, k))
        self.n = system.dofmap.n
        self.T = system.T

    def angles_of(self, theta: float) -> dict[str, float]:
        a, b, c, d = self.s.fourbar.lengths
        A = np.array([a * math.cos(theta), a * math.sin(theta)])
        v = np.array([d, 0.0]) - A
        f = math.hypot(*v)
        x = (b * b - c * c + f * f) / (2 * f)
        h = math.sqrt(b * b - x * x)
        ev = v / f
        B = A + x * ev + h * np.array([-ev[1], ev[0]])
        return {"crank": theta, "coupler": math.atan2(B[1] - A[1], B[0] - A[0]),
                "rocker": math.atan2(-B[1], d - B[0])}

    def matrices(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        ang = self.angles_of(theta)
        M = np.zeros((self.n, self.n))
        K = np.zeros((self.n, self.n))
        for e, m, k in self.local:
            c, s = math.cos(ang[e.link]), math.sin(ang[e.link])
            R = np.eye(8)
            for o in (0, 4):
                R[o:o + 2, o:o + 2] = [[c, s], [-s, c]]
            me, ke = R.T @ m @ R, R.T @ k @ R
            for i, gi in enumerate(e.dofs):
                if gi < 0:
                    continue
                for j, gj in enumerate(e.dofs):
                    if gj >= 0:
                        M[gi, gj] += me[i, j]
                        K[gi, gj] += ke[i, j]
        if self.s.motor_matrices is not None:
            mi = list(self.s.dofmap.motor)
            M[np.ix_(mi, mi)] += self.s.motor_matrices[0]
            K[np.ix_(mi, mi)] += self.s.motor_matrices[1]
        return M, K

    def sweep(self, angles: np.ndarray, count: int) -> np.ndarray:
        out = []
        for th in angles:
            M, K = self.matrices(th)
            Mq, Kq = self.T.T @ M @ self.T, self.T.T @ K @ self.T
            lam = sl.eigh(Kq, Mq, eigvals_only=True, subset_by_index=[0, count - 1])
            out.append(np.sqrt(lam) / (2 * math.pi))
        return np.array(out)

    def modal(self, count: int, samples: int = 256, terms: int = 12) -> dict[str, np.ndarray]:
        s = self.s
        W = s.design.operating.crank_speed
        th = 2 * np.pi * np.arange(samples) / samples
        Uw, Ue = s.kinematic_coefficients(th)
        Q = np.array([-self.matrices(t)[0] @ Uw[j] * W**2 for j, t in enumerate(th)])
        C = np.fft.rfft(Q, axis=0)[1:terms + 1] * 2 / samples
        M, K = self.matrices(0.0)
        Mq, Kq = self.T.T @ M @ self.T, self.T.T @ K @ self.T
        lam, phi = sl.eigh(Kq, Mq, subset_by_index=[0, count - 1])
        phi = self.T @ phi
        c = s.coupling
        return {"omega": np.sqrt(lam), "F0D": C @ phi, "K01": [phi.T @ k @ phi for k in c.K1],
                "K0eps": [phi.T @ k @ phi for k in c.K_eps], "phiT_M_Ueps": phi.T @ M @ Ue[0]}


def main(repeats: int = 7) -> None:
    angles = np.linspace(0, 2 * np.pi, 360, endpoint=False)
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, python {sys.version.split()[0]}")
    for variant in ("1-links", "2-links"):
        s = MotorLinkageSystem(paper_design(variant))
        base = Baseline(s)
        ours = s.sweep(angles, 5, shapes=False).frequencies_hz  # warm-up (maps the Function)
        ref = base.sweep(angles, 5)
        err = np.abs(ours / ref - 1).max()
        t_ours = median_time(lambda: s.sweep(angles, 5, shapes=False), repeats)
        t_shapes = median_time(lambda: s.sweep(angles, 5), repeats)
        t_base = median_time(lambda: base.sweep(angles, 5), max(3, repeats // 2))
        print(f"[{variant}] 360-angle sweep, 5 modes ({s.dofmap.n_independent} DOFs): motorlink {t_ours * 1e3:.1f} ms, "
              f"numpy/scipy loop {t_base * 1e3:.1f} ms, ratio {t_base / t_ours:.1f}x (max rel. diff {err:.1e}); "
              f"with mode shapes {t_shapes * 1e3:.1f} ms")
        s.modal(5)  # warm-up
        mb = base.modal(5)
        ms = s.modal(5)
        errm = np.abs(ms.omega / mb["omega"] - 1).max()
        t_ours = median_time(lambda: s.modal(5), repeats)
        t_base = median_time(lambda: base.modal(5), max(3, repeats // 2))
        print(f"[{variant}] modal reduction (5 modes, N = 12, 256 FFT samples): motorlink {t_ours * 1e3:.1f} ms, "
              f"numpy/scipy loop {t_base * 1e3:.1f} ms, ratio {t_base / t_ours:.1f}x (max rel. diff omega {errm:.1e})")


if __name__ == "__main__":
    main()
