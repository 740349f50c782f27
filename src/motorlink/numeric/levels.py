"""Block elimination over the levels of the state-coupling graph (sparse collocation solves).

The collocation Jacobian couples the unknowns of state a only with those of the states b that
``f_a`` depends on (``df_a/dx_b != 0``).  A breadth-first search of that graph from a peripheral
state sorts the states into levels; an edge joins only states of the same or of adjacent levels,
so with the unknowns and equations ordered level by level (all mesh and stage values of a level
together) the Jacobian is block TRIDIAGONAL, whatever the problem.  For a chain or a beam mesh the
levels hold one or two coordinates, the blocks are ``(states of the level) x N (d + 1)`` wide and
the cost of a solve grows linearly with the number of states, where the condensation of
:mod:`.collocation` grows with its cube (dense ``d nx`` interval blocks and ``nx x nx`` transfer
matrices).

:class:`LevelSolver` does block LU (LAPACK ``getrf`` per diagonal block, partial pivoting inside
the blocks) of the bordered continuation matrix ``[[J, c], [r^T, rho]]``: the parameter column and
the arclength row are carried along the elimination and join the LAST level's pivot, so the
bordered system is solved without forming ``J^{-1}`` and stays regular at folds, where J itself is
singular.  (Golub & Van Loan 2013, Sec. 4.5.4, block tridiagonal LU; Govaerts 2000, Ch. 3,
bordered systems.)  Callers check the residual and fall back to a general sparse LU.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sps
from scipy.linalg.lapack import dgetrf as _getrf
from scipy.linalg.lapack import dgetrs as _getrs
from scipy.sparse.csgraph import breadth_first_order, connected_components

__all__ = ["state_levels", "LevelSolver", "batched_block_tridiagonal_solve", "LevelProjection"]


def _bfs_levels(G: sps.csr_matrix, start: int) -> dict[int, int]:
    order, pred = breadth_first_order(G, start, directed=False, return_predecessors=True)
    lev = {int(start): 0}
    for v in order[1:]:
        lev[int(v)] = lev[int(pred[v])] + 1
    return lev


def _merge_undamped(P: sps.csr_matrix) -> np.ndarray:
    """Group of every state: a state whose rate does not depend on itself (``q' = v``) joins the
    states it depends on, so that no diagonal block is the bare derivative operator (singular on
    periodic functions: constants are in its kernel).  Union-find over the pattern."""
    nx = P.shape[0]
    parent = np.arange(nx)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    diag = np.asarray(P.diagonal()) != 0
    for a in range(nx):
        if diag[a]:
            continue
        for b in P.indices[P.indptr[a]:P.indptr[a + 1]]:
            ra, rb = find(a), find(int(b))
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([find(a) for a in range(nx)])
    _, group = np.unique(roots, return_inverse=True)
    return group


def state_levels(pattern: sps.spmatrix) -> np.ndarray:
    """Level of every state (BFS distance from a pseudo-peripheral state, per connected component;
    components are stacked one after the other).

    ``pattern`` is the (nx x nx) sparsity of ``df/dx``; it is symmetrised.  Edges join only states
    of the same or of adjacent levels.  A state whose rate does not depend on itself is kept in the
    level of the states its rate depends on (a coordinate with its velocity, ``q' = v``): the
    diagonal block of such a state alone would be singular.
    """
    P = sps.csr_matrix(pattern, dtype=float)
    P.data[:] = 1.0
    group = _merge_undamped(P)
    Q = sps.csr_matrix((np.ones(group.size), (group, np.arange(group.size))), shape=(group.max() + 1, group.size))
    G = ((Q @ (P + P.T) @ Q.T) > 0).astype(float).tocsr()
    G.setdiag(0)
    G.eliminate_zeros()
    ncomp, labels = connected_components(G, directed=False)
    deg = np.diff(G.indptr)
    level = np.zeros(G.shape[0], dtype=int)  # per group
    offset = 0
    for c in range(ncomp):
        nodes = np.flatnonzero(labels == c)
        start = int(nodes[np.argmin(deg[nodes])])
        for _ in range(3):  # George & Liu pseudo-peripheral node: restart from the farthest, thinnest
            lev = _bfs_levels(G, start)
            far = max(lev.values())
            cand = [v for v, lv in lev.items() if lv == far]
            nxt = min(cand, key=lambda v: deg[v])
            if max(_bfs_levels(G, nxt).values()) <= far:
                break
            start = nxt
        lev = _bfs_levels(G, start)
        for v, lv in lev.items():
            level[v] = offset + lv
        offset += max(lev.values()) + 1
    return level[group]


class LevelSolver:
    """Block-tridiagonal LU of a bordered sparse system whose unknowns and equations carry levels.

    Parameters
    ----------
    rows, cols : ndarray
        Triplet pattern of the square part J (n x n); entries with ``cols == n`` are the bordering
        column c (the parameter derivative).
    n : int
    row_level, col_level : ndarray (n)
        Level of every equation and unknown; each level has as many equations as unknowns and
        every entry joins equal or adjacent levels.
    """

    def __init__(self, rows, cols, n: int, row_level, col_level) -> None:
        rows, cols = np.asarray(rows), np.asarray(cols)
        self.n = n
        L = int(max(row_level.max(), col_level.max())) + 1
        self.L = L
        r_order = np.lexsort((np.arange(n), row_level))
        c_order = np.lexsort((np.arange(n), col_level))
        self.r_order, self.c_order = r_order, c_order
        sizes = np.bincount(col_level, minlength=L)
        if not np.array_equal(sizes, np.bincount(row_level, minlength=L)):
            raise ValueError("LevelSolver: every level needs as many equations as unknowns")
        self.sizes = sizes
        self.start = np.concatenate([[0], np.cumsum(sizes)])
        r_pos = np.empty(n, dtype=int)
        c_pos = np.empty(n, dtype=int)
        r_pos[r_order] = np.arange(n)
        c_pos[c_order] = np.arange(n)
        lr = row_level[rows]
        sq = cols < n
        lc = np.where(sq, col_level[np.minimum(cols, n - 1)], -1)
        if np.any(sq & (np.abs(lr - lc) > 1)):
            raise ValueError("LevelSolver: an entry joins non-adjacent levels")
        # flat buffers: diagonal, lower (l, l-1), upper (l, l+1) blocks, and the column c
        offD = np.concatenate([[0], np.cumsum(sizes * sizes)])
        offL = np.concatenate([[0], np.cumsum(sizes * np.concatenate([[0], sizes[:-1]]))])
        offU = np.concatenate([[0], np.cumsum(sizes * np.concatenate([sizes[1:], [0]]))])
        self.D = np.zeros(offD[-1])
        self.Lo = np.zeros(offL[-1])
        self.Up = np.zeros(offU[-1])
        self.c = np.zeros(n)
        lrow = r_pos[rows] - self.start[lr]
        lcol = np.where(sq, c_pos[np.minimum(cols, n - 1)] - self.start[np.maximum(lc, 0)], 0)
        self._sel = []
        for kind, buf, off, mask in (
            ("D", self.D, offD, sq & (lc == lr)),
            ("L", self.Lo, offL, sq & (lc == lr - 1)),
            ("U", self.Up, offU, sq & (lc == lr + 1)),
        ):
            width = sizes[lc[mask]]
            flat = off[lr[mask]] + lrow[mask] * width + lcol[mask]
            self._sel.append((buf, np.flatnonzero(mask), flat))
        cm = ~sq
        self._sel.append((self.c, np.flatnonzero(cm), r_pos[rows[cm]]))
        s = sizes
        self.Dv = [self.D[offD[i]:offD[i + 1]].reshape(s[i], s[i]) for i in range(L)]
        self.Lv = [self.Lo[offL[i]:offL[i + 1]].reshape(s[i], s[i - 1] if i else 0) for i in range(L)]
        self.Uv = [self.Up[offU[i]:offU[i + 1]].reshape(s[i], s[i + 1] if i + 1 < L else 0) for i in range(L)]
        # the coupling blocks are sparse (a level meets its neighbours through a few states at the
        # same times): keep their structurally nonzero rows / columns only
        def nz_rows_cols(buf, off, i, shape):
            mask = np.zeros(shape, dtype=bool)
            for bb, idx, flat in self._sel:
                if bb is buf:
                    f = flat[(flat >= off[i]) & (flat < off[i + 1])] - off[i]
                    mask.flat[f] = True
            return np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))

        s_ = sizes
        self.u_cols = [nz_rows_cols(self.Up, offU, i, (s_[i], s_[i + 1]))[1] if i + 1 < L else np.zeros(0, int)
                       for i in range(L)]
        self.l_rc = [nz_rows_cols(self.Lo, offL, i, (s_[i], s_[i - 1])) if i else (np.zeros(0, int),) * 2
                     for i in range(L)]
        # the same index sets as slices where they are ranges, and the 2-D selections of the
        # elimination built once (np.ix_ per level and solve cost ~30 us each, a third of a
        # Newton step of a 24-mass chain: measured)
        self._lr = [_as_index(lr) for lr, _ in self.l_rc]
        self._lcc = [_as_index(lc) for _, lc in self.l_rc]
        self._uc = [_as_index(c) for c in self.u_cols]
        self._lo_sel = [None] + [_cross(self.l_rc[i][0], self.l_rc[i][1]) for i in range(1, L)]
        self._su_sel = [_cross(self.l_rc[i + 1][0], self.u_cols[i]) for i in range(L - 1)]
        # views of the coupling blocks' nonzero parts where both index sets are ranges (else None)
        self._Lo_nz = [None] + [self.Lv[i][sel] if isinstance(sel[0], slice) else None
                                for i, sel in enumerate(self._lo_sel[1:], start=1)]
        # [J, c] as CSR for residual checks: CSR stores the (distinct) entries sorted by (row, col)
        self._csr = sps.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n + 1))
        self._csr.sort_indices()
        self._csr_from_triplet = np.lexsort((cols, rows))

    # ------------------------------------------------------------------ values
    def set_values(self, values: np.ndarray) -> None:
        """Values of the pattern's entries (in the order of ``rows, cols``)."""
        for buf, idx, flat in self._sel:
            buf[flat] = values[idx]
        self._csr.data[:] = values[self._csr_from_triplet]

    def matvec(self, x: np.ndarray) -> np.ndarray:
        """``[J, c] @ x`` (x of length n + 1, or (n + 1, k))."""
        return self._csr @ x

    def residual_ratio(self, x: np.ndarray, b: np.ndarray) -> float:
        """Componentwise backward error ``max |[J, c] x - b| / (|[J, c]| |x| + |b|)`` of a solution."""
        res = np.abs(self._csr @ x - b)
        A = self._csr.copy()
        A.data = np.abs(A.data)
        den = A @ np.abs(x) + np.abs(b)
        with np.errstate(invalid="ignore", divide="ignore"):
            q = np.where(den > 0, res / np.where(den > 0, den, 1.0), np.where(res > 0, np.inf, 0.0))
        return float(np.max(q))

    def _lower(self, i: int) -> np.ndarray:
        """The nonzero rows and columns of the coupling block (i, i - 1) at the current values (a
        view of the block when both are ranges, else a copy)."""
        v = self._Lo_nz[i]
        return v if v is not None else self.Lv[i][self._lo_sel[i]]

    # ------------------------------------------------------------------ solve
    def factor(self) -> None:
        """Block LU of J (current values) kept for :meth:`solve` with many right-hand sides."""
        L = self.L
        self._lu = []
        self._ZU = []
        S = self.Dv[0]
        for i in range(L):
            lu, piv, info = _getrf(S)
            if info != 0:
                raise np.linalg.LinAlgError(f"LevelSolver: singular diagonal block at level {i}")
            self._lu.append((lu, piv))
            if i + 1 == L:
                break
            ZU, _ = _getrs(lu, piv, np.ascontiguousarray(self.Uv[i][:, self._uc[i]]))
            self._ZU.append(ZU)
            S = self.Dv[i + 1].copy()
            S[self._su_sel[i]] -= self._lower(i + 1) @ ZU[self._lcc[i + 1]]

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``J^{-1} b`` with the factors of :meth:`factor` (b: (n, k)); returns (n, k)."""
        L, st = self.L, self.start
        b = np.asarray(b, dtype=float).reshape(self.n, -1)[self.r_order]
        ys = []
        g = b[st[0]:st[1]]
        for i in range(L):
            y, _ = _getrs(*self._lu[i], g)
            ys.append(y)
            if i + 1 == L:
                break
            g = b[st[i + 1]:st[i + 2]].copy()
            g[self._lr[i + 1]] -= self._lower(i + 1) @ y[self._lcc[i + 1]]
        xs = [None] * L
        xs[L - 1] = ys[L - 1]
        for i in range(L - 2, -1, -1):
            xs[i] = ys[i] - self._ZU[i] @ xs[i + 1][self._uc[i]]
        xp = np.vstack(xs)
        x = np.empty_like(xp)
        x[self.c_order] = xp
        return x

    def solve_bordered(self, b: np.ndarray, r: np.ndarray, rho: float, phi: np.ndarray,
                       bordered: bool = True) -> np.ndarray:
        """Solve ``[[J, c], [r^T, rho]] [x; y] = [b; phi]`` (b: (n, k), phi: (k,)); returns (n + 1, k).

        With ``bordered=False`` solves ``J x = b`` (returns (n, k)).  Raises
        ``np.linalg.LinAlgError`` when a diagonal block is singular.
        """
        L, st = self.L, self.start
        b = np.asarray(b, dtype=float).reshape(self.n, -1)[self.r_order]
        k = b.shape[1]
        c = self.c if bordered else np.zeros(self.n)  # stored in level order
        rr = np.asarray(r, dtype=float)[:-1][self.c_order] if bordered else np.zeros(self.n)
        rho_t = float(rho) if bordered else 0.0
        phi_t = np.asarray(phi, dtype=float).reshape(k).copy() if bordered else np.zeros(k)
        Zs = []
        S = self.Dv[0]
        g = b[st[0]:st[1]]
        ct = c[st[0]:st[1]]
        rt = rr[st[0]:st[1]]
        for i in range(L - 1):
            uc = self._uc[i]
            nu = self.u_cols[i].size
            lu, piv, info = _getrf(S)
            if info != 0:
                raise np.linalg.LinAlgError(f"LevelSolver: singular diagonal block at level {i}")
            Z, info = _getrs(lu, piv, np.column_stack([self.Uv[i][:, uc], g, ct]))
            Zs.append(Z)
            ZU, Zg, Zc = Z[:, :nu], Z[:, nu:nu + k], Z[:, -1]
            lr, lcc = self._lr[i + 1], self._lcc[i + 1]
            Lo = self._lower(i + 1)
            S = self.Dv[i + 1].copy()
            S[self._su_sel[i]] -= Lo @ ZU[lcc]
            g = b[st[i + 1]:st[i + 2]].copy()
            g[lr] -= Lo @ Zg[lcc]
            ct = c[st[i + 1]:st[i + 2]].copy()
            ct[lr] -= Lo @ Zc[lcc]
            phi_t -= rt @ Zg
            rho_t -= float(rt @ Zc)
            rt_new = rr[st[i + 1]:st[i + 2]].copy()
            rt_new[uc] -= rt @ ZU
            rt = rt_new
        m = self.sizes[L - 1]
        if bordered:
            K = np.zeros((m + 1, m + 1))
            K[:m, :m] = S
            K[:m, m] = ct
            K[m, :m] = rt
            K[m, m] = rho_t
            sol = np.linalg.solve(K, np.vstack([g, phi_t[None, :]]))
            xl, y = sol[:m], sol[m]
        else:
            xl, y = np.linalg.solve(S, g), np.zeros(k)
        xs = [None] * L
        xs[L - 1] = xl
        for i in range(L - 2, -1, -1):
            Z = Zs[i]
            nu = self.u_cols[i].size
            xs[i] = Z[:, nu:nu + k] - Z[:, :nu] @ xs[i + 1][self._uc[i]] - np.outer(Z[:, -1], y)
        xp = np.vstack(xs)
        x = np.empty_like(xp)
        x[self.c_order] = xp
        return np.vstack([x, y[None, :]]) if bordered else x


def batched_block_tridiagonal_solve(D: list, Lo: list, Up: list, rhs: list) -> list:
    """Solve many block-tridiagonal systems at once (leading batch axis): ``D[l]`` (B, m_l, m_l),
    ``Lo[l]`` (B, m_l, m_{l-1}) (``Lo[0]`` unused), ``Up[l]`` (B, m_l, m_{l+1}) (last unused) and
    ``rhs[l]`` (B, m_l, k); returns the solution blocks ``x[l]`` (B, m_l, k).  Block Thomas
    elimination; the small diagonal pivots are inverted explicitly (batched LAPACK ``getri``, then
    one batched product: far cheaper than a batched ``gesv`` per level for blocks of a few states)."""
    L = len(D)
    Zs = []
    S, g = D[0], rhs[0]
    for i in range(L - 1):
        m1 = Up[i].shape[2]
        Z = np.linalg.inv(S) @ np.concatenate([Up[i], g], axis=2)
        Zs.append(Z)
        S = D[i + 1] - Lo[i + 1] @ Z[:, :, :m1]
        g = rhs[i + 1] - Lo[i + 1] @ Z[:, :, m1:]
    xs = [None] * L
    xs[L - 1] = np.linalg.inv(S) @ g
    for i in range(L - 2, -1, -1):
        m1 = Up[i].shape[2]
        xs[i] = Zs[i][:, :, m1:] - Zs[i][:, :, :m1] @ xs[i + 1]
    return xs



def _cross(rows: np.ndarray, cols: np.ndarray):
    """The 2-D selection ``rows x cols``: a pair of slices where both are ranges (a view, and
    in-place updates through it), else ``np.ix_``."""
    r, c = _as_index(rows), _as_index(cols)
    if isinstance(r, slice) and isinstance(c, slice):
        return r, c
    return np.ix_(np.asarray(rows, dtype=int), np.asarray(cols, dtype=int))


def _as_index(a: np.ndarray):
    """A sorted index array as a slice when it is an arithmetic progression (a view, not a copy)."""
    a = np.asarray(a, dtype=int)
    if a.size == 0:
        return a
    step = int(a[1] - a[0]) if a.size > 1 else 1
    if step > 0 and np.array_equal(a, np.arange(a[0], a[0] + step * a.size, step)):
        return slice(int(a[0]), int(a[0]) + step * (a.size - 1) + 1, step)
    return a


class LevelProjection:
    """``proj @ X_l`` for every level l of ``X = A^{-1} diag(rhs, .., rhs)``, for a batch of
    block-tridiagonal systems A of one sparsity, without forming X.

    Parameters
    ----------
    L, k : int
        Levels and unknowns per level (A is L k square).
    lower_cols, upper_cols : list of ndarray
        The structurally nonzero columns of the coupling blocks: ``lower_cols[l]`` of block
        (l, l - 1) (columns of level l - 1), ``upper_cols[l]`` of block (l, l + 1) (columns of level
        l + 1), sorted; ``lower_cols[0]`` and ``upper_cols[L - 1]`` are unused (may be None).  Their
        values come with all k rows of level l, beside the right-hand side (:meth:`__call__`).
    rhs : ndarray (k, r)
        The right-hand side block of every level: the right-hand side is block DIAGONAL,
        ``diag(rhs, .., rhs)`` (L k x L r).
    proj : ndarray (q, k)
        The combination of each level's unknowns that is returned.

    Attributes
    ----------
    widths : list of int
        Columns of the operand ``W_l = [rhs | -lower block | -upper block]`` of every level.
    lower_slots, upper_slots : list of slice
        Where the two coupling blocks sit among those columns.

    Notes
    -----
    Block Thomas elimination as :func:`batched_block_tridiagonal_solve` (the same pivots, explicit
    inverses of the small Schur complements ``S_l``), arranged for the structure of the right-hand
    side: after the forward sweep the right-hand side of level l is nonzero only in the columns of
    the levels <= l (lower block-triangular fill), and it enters the next level only through the
    columns the coupling block (l + 1, l) reads; the back substitution needs of each level only
    ``proj`` and the rows the coupling (l - 1, l) reads.  So only ``P_l S_l^{-1}`` with ``P_l =
    [proj; those rows]`` is formed (one product with ``W_l`` gives its right-hand side and both
    couplings), and every product is over nonzero columns and coupling rows: O(L^2 k r p) flops for
    the forward sweep and O(L^2 r p u) for the back substitution (p rows of ``P_l``, u coupling
    columns), where the full solve costs O(L^2 k^2 r).  (Golub & Van Loan 2013, Sec. 4.5.4, block
    tridiagonal LU.)
    """

    def __init__(self, L: int, k: int, lower_cols: list, upper_cols: list, rhs: np.ndarray,
                 proj: np.ndarray) -> None:
        self.L, self.k = L, k
        self.rhs = np.asarray(rhs, dtype=float)
        self.r = r = self.rhs.shape[1]
        self.q = q = proj.shape[0]
        empty = np.zeros(0, dtype=int)
        self.upper_cols = [empty if c is None or l + 1 == L else np.asarray(c, dtype=int)
                           for l, c in enumerate(upper_cols)]
        self.lower_cols = [empty if c is None or l == 0 else np.asarray(c, dtype=int)
                           for l, c in enumerate(lower_cols)]
        nlo = [c.size for c in self.lower_cols]
        self.widths = [r + nlo[l] + self.upper_cols[l].size for l in range(L)]
        self.lower_slots = [slice(r, r + nlo[l]) for l in range(L)]
        self.upper_slots = [slice(r + nlo[l], self.widths[l]) for l in range(L)]
        # rows of level l that a neighbour reads: first the columns of the coupling (l + 1, l) (the
        # forward sweep), then those of (l - 1, l) not among them (the back substitution)
        self.P, self.fwd, self.back = [], [], []
        for l in range(L):
            f = self.lower_cols[l + 1] if l + 1 < L else empty
            b = self.upper_cols[l - 1] if l else empty
            rows = np.concatenate([f, np.setdiff1d(b, f)])
            self.P.append(np.vstack([proj, np.eye(k)[rows]]))
            self.fwd.append(slice(q, q + f.size))
            self.back.append(_as_index(q + np.array([int(np.flatnonzero(rows == v)[0]) for v in b], dtype=int)))
        self._upper_idx = [_as_index(c) for c in self.upper_cols]

    def operand_template(self) -> np.ndarray:
        """The operands ``W_l`` of all levels, flattened one after the other (row-major, k x
        ``widths[l]`` each), with the right-hand side filled in and zero couplings."""
        return np.concatenate([np.hstack([self.rhs, np.zeros((self.k, w - self.r))]).ravel() for w in self.widths])

    def __call__(self, D: np.ndarray, W: list) -> np.ndarray:
        """The projections for the batch.

        Parameters
        ----------
        D : ndarray (B, L, k, k)
            Diagonal blocks.
        W : list of ndarray
            ``W[l]`` (B, k, widths[l]): ``[rhs | -block (l, l - 1) on lower_cols[l] | -block (l, l + 1)
            on upper_cols[l]]``, the coupling blocks NEGATED (:meth:`operand_template`).

        Returns
        -------
        ndarray (B, L, q, L r)
            ``proj @ X_l``: rows of level l, columns of all levels.

        Raises
        ------
        numpy.linalg.LinAlgError
            When a Schur complement is singular.
        """
        L, q, r = self.L, self.q, self.r
        B = D.shape[0]
        Zg, nZU = [], []  # per level: P_l S_l^{-1} g_l (B, p_l, (l + 1) r) and -P_l S_l^{-1} U_l
        S = D[:, 0]
        for l in range(L):
            QW = self.P[l] @ np.linalg.inv(S) @ W[l]  # P_l S_l^{-1} [rhs | -L_l | -U_l]
            G = np.empty((B, QW.shape[1], (l + 1) * r))
            G[:, :, l * r:] = QW[:, :, :r]
            if l:  # the level's right-hand side is -L_l (S^{-1} g)_{l-1} on the earlier columns
                np.matmul(QW[:, :, self.lower_slots[l]], Zg[l - 1][:, self.fwd[l - 1]], out=G[:, :, : l * r])
            Zg.append(G)
            if l + 1 == L:
                break
            nZ = QW[:, :, self.upper_slots[l]]  # -P_l S_l^{-1} U_l on its nonzero columns
            nZU.append(nZ)
            S = D[:, l + 1].copy()
            S[:, :, self._upper_idx[l]] -= W[l + 1][:, :, self.lower_slots[l + 1]] @ nZ[:, self.fwd[l]]
        out = np.empty((B, L, q, L * r))
        X = Zg[L - 1]
        out[:, L - 1] = X[:, :q]
        for l in range(L - 2, -1, -1):
            X = nZU[l] @ X[:, self.back[l + 1]]
            X[:, :, : (l + 1) * r] += Zg[l]
            out[:, l] = X[:, :q]
        return out
