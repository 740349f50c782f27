"""Floquet stability of periodic orbits: multipliers, Hill's method, stability labels.

Multipliers come from the monodromy matrix (collocation condensation or shooting
sensitivities, see :mod:`.collocation`) or from Hill's method for harmonic balance: the
eigenvalues of minus the HB Jacobian (the Hill matrix) are Floquet exponents ``lambda + i k w``;
the ``nx`` of them with the smallest imaginary part are kept (Moore 2005; Peletan et al. 2013),
``mu = exp(lambda T)``.  The labels and test functions feed the bifurcation detection of
:mod:`.continuation`.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import scipy.sparse as sps
from scipy.sparse.csgraph import connected_components

__all__ = [
    "eigenvalues_sorted",
    "hill_multipliers",
    "hill_blocks",
    "stability_label",
    "is_stable",
    "drop_trivial",
    "classify_multipliers",
]


def eigenvalues_sorted(M: np.ndarray) -> np.ndarray:
    """Eigenvalues of a monodromy matrix, largest modulus first (closed form for 2 x 2)."""
    if M.shape == (2, 2):
        tr = M[0, 0] + M[1, 1]
        det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
        disc = complex(0.25 * tr * tr - det)
        r = disc**0.5
        a, b = 0.5 * tr + r, 0.5 * tr - r
        if disc.real >= 0 and disc.imag == 0:
            a, b = complex(a.real, 0.0), complex(b.real, 0.0)
        return np.array([a, b] if abs(a) >= abs(b) else [b, a])
    ev = np.linalg.eigvals(M)
    return ev[np.argsort(-np.abs(ev))]


def hill_multipliers(hill_matrix: np.ndarray, period: float, nx: int,
                     blocks: Sequence[np.ndarray] | None = None) -> np.ndarray:
    """Floquet multipliers from the Hill matrix ``H`` (exponents are ``eig(H)``).

    Parameters
    ----------
    hill_matrix : ndarray (nx(2H+1), nx(2H+1))
        Jacobian of ``f`` minus the frequency-derivative operator in the Fourier basis.
    period : float
        Period T of the orbit.
    nx : int
        Number of states; that many exponents are kept (smallest ``|Im|``).
    blocks : index arrays partitioning the rows, optional
        Sets of unknowns no entry of ``H`` couples to the others (:func:`hill_blocks`): the
        spectrum is the union of the blocks' spectra, each a smaller eigenproblem (the same
        exponents; one block is the whole matrix).
    """
    if blocks is not None and len(blocks) > 1:
        parts = []
        for size in sorted({len(b) for b in blocks}):  # one batched eigvals per block size
            idx = np.array([b for b in blocks if len(b) == size])
            parts.append(np.linalg.eigvals(hill_matrix[idx[:, :, None], idx[:, None, :]]).ravel())
        ev = np.concatenate(parts)
    else:
        ev = np.linalg.eigvals(hill_matrix)
    idx = np.argsort(np.abs(ev.imag), kind="stable")[:nx]
    mult = np.exp(ev[idx] * period)
    return mult[np.argsort(-np.abs(mult))]


def hill_blocks(rows: np.ndarray, cols: np.ndarray, n: int) -> list[np.ndarray]:
    """The unknowns of an ``n x n`` matrix with structural nonzeros at ``(rows, cols)`` grouped
    into the connected components of its (undirected) coupling graph: after a symmetric
    permutation the matrix is block diagonal with these blocks (for :func:`hill_multipliers`)."""
    rows, cols = np.asarray(rows, int), np.asarray(cols, int)
    keep = (rows < n) & (cols < n)
    graph = sps.coo_matrix((np.ones(int(keep.sum())), (rows[keep], cols[keep])), shape=(n, n))
    count, label = connected_components(graph, directed=False)
    return [np.nonzero(label == k)[0] for k in range(count)]


def drop_trivial(mult: np.ndarray, count: int = 1) -> np.ndarray:
    """Remove the ``count`` multipliers closest to +1 (trivial ones of autonomous orbits)."""
    m = np.asarray(mult)
    for _ in range(count):
        if m.size == 0:
            break
        m = np.delete(m, int(np.argmin(np.abs(m - 1.0))))
    return m


def is_stable(mult: np.ndarray, tol: float = 1e-6) -> bool:
    """All multipliers inside the unit circle (``|mu| <= 1 + tol``)."""
    return bool(np.all(np.abs(mult) <= 1 + tol)) if len(mult) else True


def classify_multipliers(mult: np.ndarray, tol: float = 1e-9) -> tuple[int, int, int]:
    """Counts of unstable multipliers: real > 1, real < -1, complex pairs outside the circle."""
    pos = neg = cpx = 0
    for m in np.asarray(mult, dtype=complex).tolist():
        r = abs(m)
        if abs(m.imag) <= 1e-7 * max(1.0, r):
            if m.real > 1 + tol:
                pos += 1
            elif m.real < -1 - tol:
                neg += 1
        elif r > 1 + tol:
            cpx += 1
    return pos, neg, cpx // 2


def stability_label(mult: np.ndarray, tol: float = 1e-6) -> str:
    """'stable', 'unstable' (with the kind of instability) or 'neutral' (on the unit circle)."""
    m = np.asarray(mult)
    if m.size == 0:
        return "neutral"
    r = np.abs(m)
    if np.all(r < 1 - tol):
        return "stable"
    if np.all(r <= 1 + tol):
        return "neutral"
    pos, neg, cpx = classify_multipliers(m, tol)
    kinds = []
    if pos:
        kinds.append(f"{pos} real > 1")
    if neg:
        kinds.append(f"{neg} real < -1")
    if cpx:
        kinds.append(f"{cpx} complex pair(s)")
    return "unstable (" + ", ".join(kinds) + ")"
