"""The modulation (slow-flow) equations in polar and Cartesian form (paper Section 3).

From the reconstituted solvability conditions ``dA_r/dT1 = G_r(A, conj(A), exp(i s T1))``
(:mod:`.secular`) of the paper's modal equations, Eq. (36), this module builds

* the polar form (:func:`_polar`): ``A_r = a_r/2 exp(i beta_r)``, the autonomous phase
  combinations ``gamma_k = c_k . beta + s_k T1`` chosen as a basis of the phases that occur,
  ``a_r'`` and ``gamma_k'`` (Nayfeh & Mook 1979, Sec. 4.1.4, 6.3);
* the Cartesian form (:func:`_cartesian`): ``A_r = (p_r - i q_r)/2 exp(i nu_r T1)`` with the
  rotation rates ``nu_r`` that make the flow autonomous where possible (Nayfeh & Mook 1979,
  Sec. 4.1.6);

and writes exponentials as real cos/sin forms (:func:`_real_form`). The phases
``exp(i beta)`` are found in numerators and (symbolic) denominators alike (:func:`_exp_split`).
Hands the equations to :class:`motorlink.perturbation.mms.SolvabilityResult`.
"""
from __future__ import annotations

import sympy as sp

from ..errors import DerivationError
from .exact_forms import fresh_name
from .expansion import T1

__all__: list[str] = []  # internals of solvability_conditions (motorlink.perturbation.mms)


def _real_form(expr: sp.Expr) -> sp.Expr:
    """A real expression written with exponentials ``exp(I*x)`` as cos/sin (imaginary parts cancel)."""
    e = sp.expand(sp.expand(expr).rewrite(sp.cos), trig=False)
    re_, im_ = e.as_real_imag()
    if sp.simplify(im_) != 0:
        raise DerivationError(f"internal: the first-order solution is not real (imaginary part {sp.sstr(im_)})")
    if re_ == 0:
        return sp.Integer(0)
    re_ = sp.expand(sp.trigsimp(re_))
    return sp.collect(re_, sorted(re_.atoms(sp.cos, sp.sin), key=sp.default_sort_key))


def _has_phase(expr: sp.Expr, phase_syms: set) -> bool:
    return any(e.args[0].free_symbols & phase_syms for e in expr.atoms(sp.exp))


def _exp_split(term: sp.Expr, phase_syms: set) -> tuple[sp.Expr, sp.Expr]:
    """term = coef * exp(I*phase) with the phase linear in ``phase_syms``; returns (coef, phase).

    The exponentials are found in the numerator AND the denominator: ``expand`` pushes a
    factor ``exp(-I*beta)`` into a symbolic denominator, ``1/(8*w0**3*exp(I*beta) -
    8*w0*Omega1**2*exp(I*beta))``; such an Add is factored (``factor_terms``) and its phase
    subtracted. The part of an exponent free of ``phase_syms`` (a constant forcing phase)
    stays in the coefficient. A phase that cannot be factored out raises
    :class:`DerivationError` (never reported as non-autonomous by mistake).
    """
    coef: list[sp.Expr] = []
    phase: list[sp.Expr] = []

    def walk(f: sp.Expr, ex: sp.Expr) -> None:
        if not _has_phase(f, phase_syms):
            coef.append(f ** ex)
            return
        if isinstance(f, sp.exp):
            arg = sp.expand(f.args[0] * ex / sp.I)
            ph = sp.Add(*[t for t in sp.Add.make_args(arg) if t.free_symbols & phase_syms])
            rest = sp.expand(arg - ph)
            phase.append(ph)
            if rest != 0:
                coef.append(sp.exp(sp.I * rest))
            return
        if isinstance(f, sp.Pow) and f.exp.is_Rational:
            walk(f.base, f.exp * ex)
            return
        if isinstance(f, sp.Mul):
            if ex.is_integer:
                for g in f.args:
                    walk(g, ex)
                return
            if all(isinstance(g, sp.exp) or not _has_phase(g, phase_syms) for g in f.args):
                for g in f.args:
                    if isinstance(g, sp.exp):
                        walk(g, ex)
                coef.append(sp.Mul(*[g for g in f.args if not isinstance(g, sp.exp)]) ** ex)
                return
        if isinstance(f, sp.Add):
            g = sp.factor_terms(f)
            if isinstance(g, sp.Mul) and not any(isinstance(h, sp.Add) and _has_phase(h, phase_syms) for h in g.args):
                walk(g, ex)
                return
        raise DerivationError(
            f"internal: cannot separate the phase exp(I*(...)) in {sp.sstr(f)} (term {sp.sstr(term)}) of the "
            "polar/Cartesian modulation equations")

    walk(sp.sympify(term), sp.Integer(1))
    return sp.Mul(*coef), sp.expand(sp.Add(*phase))


def _re_im(e: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    ec = e.subs(sp.I, -sp.I)
    return sp.expand((e + ec) / 2), sp.expand((e - ec) / (2 * sp.I))


def _polar(o, G, A, B, slow, T1=T1, taken: set | None = None):
    n = o.n
    taken = set(o.taken) if taken is None else taken
    a = tuple(sp.Symbol(fresh_name(f"a{r + 1}" if n > 1 else "a", taken), positive=True) for r in range(n))
    beta = tuple(sp.Symbol(fresh_name(f"beta{r + 1}" if n > 1 else "beta", taken), real=True) for r in range(n))
    sub = {}
    for r in range(n):
        sub[A[r]] = a[r] / 2 * sp.exp(sp.I * beta[r])
        sub[B[r]] = a[r] / 2 * sp.exp(-sp.I * beta[r])
    for E, s in slow.items():
        sub[E] = sp.exp(sp.I * s * T1)
    psyms = set(beta) | {T1}
    terms = []  # per mode: list of (coef, phase)
    phases: list[sp.Expr] = []
    for r in range(n):
        W = sp.expand(2 * G[r].xreplace(sub) * sp.exp(-sp.I * beta[r]))
        tl = []
        for term in sp.Add.make_args(W):
            c, ph = _exp_split(term, psyms)
            tl.append((c, ph))
            if ph != 0:
                canon = -ph if _neg(ph, beta, T1) else ph
                if canon not in phases:
                    phases.append(canon)
        terms.append(tl)
    # choose a basis of phase combinations
    def bvec(ph):
        return [sp.expand(ph).coeff(b) for b in beta]

    phases.sort(key=lambda ph: (sum(1 for c in bvec(ph) if c != 0), sp.default_sort_key(ph)))
    basis: list[sp.Expr] = []
    for ph in phases:
        M = sp.Matrix([bvec(b) for b in basis + [ph]])
        if M.rank() > len(basis):
            basis.append(ph)
    K = len(basis)
    gamma = tuple(sp.Symbol(fresh_name(f"gamma{k + 1}" if K > 1 else "gamma", taken), real=True) for k in range(K))
    Bm = sp.Matrix([bvec(b) for b in basis]) if K else sp.zeros(0, n)
    autonomous = True

    def express(ph):
        nonlocal autonomous
        if ph == 0:
            return sp.Integer(0)
        if K == 0:
            autonomous = False
            return ph
        lam = sp.symbols(f"l0:{K}", cls=sp.Dummy)
        sol = sp.solve([sp.Eq(sum(l * Bm[k, j] for k, l in enumerate(lam)), bvec(ph)[j]) for j in range(n)], lam, dict=True)
        if not sol:
            autonomous = False
            return ph
        sol = sol[0]
        lv = [sol.get(l, 0) for l in lam]
        comb = sum(lv[k] * gamma[k] for k in range(K))
        resid = sp.expand(ph - sum(lv[k] * basis[k] for k in range(K)))
        if resid != 0:
            autonomous = False
            comb += resid
        return comb

    re_eq, im_eq = [], []
    for r in range(n):
        e = sp.Integer(0)
        for c, ph in terms[r]:
            g = express(ph)
            e += c * (sp.cos(g) + sp.I * sp.sin(g))
        re_, im_ = _re_im(sp.expand(e))
        re_eq.append(re_)
        im_eq.append(im_)
    phase_rates = tuple(sp.expand(im_eq[r] / a[r]) for r in range(n))
    polar = list(re_eq)
    for k in range(K):
        s_k = sp.expand(basis[k]).coeff(T1)
        polar.append(sp.expand(sum(Bm[k, j] * phase_rates[j] for j in range(n)) + s_k))
    return a, beta, gamma, tuple(basis), tuple(polar), phase_rates, autonomous


def _neg(ph, beta, T1=T1):
    """Canonical sign of a phase: T1 coefficient not negative, else the last beta positive."""
    s = sp.expand(ph).coeff(T1)
    if s != 0:
        return s.could_extract_minus_sign()
    for b in reversed(beta):
        c = sp.expand(ph).coeff(b)
        if c != 0:
            return bool(c < 0)
    return False


def _cartesian(o, G, A, B, slow, T1=T1, taken: set | None = None):
    n = o.n
    taken = set(o.taken) if taken is None else taken
    rows, rhs = [], []
    for r in range(n):
        for term in sp.Add.make_args(sp.expand(G[r])):
            pw = term.as_powers_dict()
            row = [0] * n
            for j in range(n):
                row[j] += pw.get(A[j], 0) - pw.get(B[j], 0)
            row[r] -= 1
            S = sum((s * pw.get(E, 0) for E, s in slow.items()), sp.Integer(0))
            if any(row) or S != 0:
                rows.append(row)
                rhs.append(-S)
    autonomous = True
    if rows:
        M = sp.Matrix(rows)
        b = sp.Matrix(rhs)
        nu = M.pinv() * b
        nu = [sp.expand(z) for z in nu]
        if any(sp.expand(z) != 0 for z in (M * sp.Matrix(nu) - b)):
            autonomous = False
    else:
        nu = [sp.Integer(0)] * n
    p = tuple(sp.Symbol(fresh_name(f"p{r + 1}" if n > 1 else "p", taken), real=True) for r in range(n))
    q = tuple(sp.Symbol(fresh_name(f"q{r + 1}" if n > 1 else "q", taken), real=True) for r in range(n))
    sub = {}
    for r in range(n):
        sub[A[r]] = (p[r] - sp.I * q[r]) / 2 * sp.exp(sp.I * nu[r] * T1)
        sub[B[r]] = (p[r] + sp.I * q[r]) / 2 * sp.exp(-sp.I * nu[r] * T1)
    for E, s in slow.items():
        sub[E] = sp.exp(sp.I * s * T1)
    eqs = []
    for r in range(n):
        Z = sp.expand(2 * G[r].xreplace(sub) * sp.exp(-sp.I * nu[r] * T1) - sp.I * nu[r] * (p[r] - sp.I * q[r]))
        Z = sp.expand(sp.powsimp(Z, combine="exp"))
        terms = []
        for term in sp.Add.make_args(Z):
            c, ph = _exp_split(term, {T1})
            ph = sp.expand(ph)
            if ph != 0:
                autonomous = False
                c = c * sp.exp(sp.I * ph)
            terms.append(c)
        Z = sp.Add(*terms)
        re_, im_ = _re_im(Z)
        eqs += [re_, -im_]
    return p, q, tuple(nu), tuple(eqs), autonomous

