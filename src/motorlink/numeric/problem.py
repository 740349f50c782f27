"""Periodic problems: first-order ODEs x' = f(t, x, p) with periodic excitation.

A :class:`PeriodicProblem` wraps the right-hand side as one CasADi Function
``rhs(t, x, p) -> xdot`` with named parameters, and says which parameter is the
excitation frequency Omega (period ``T = 2 pi m / Omega`` for an m-th sub-harmonic)
or that the system is autonomous (free period, phase condition).  Second-order
models ``M q'' + C q' + K(t) q + f_nl(q, q', t) = F(t)`` (the linearised motor-linkage
equations, paper Eqs. (36)-(37), with ``K(t) = K0 + sum Kc_j cos(nu_j t) + Ks_j sin(nu_j t)``)
are turned into first-order form by :meth:`PeriodicProblem.from_second_order`.
The problem is handed to collocation, harmonic balance, shooting and time integration.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from motorlink.errors import DesignError

__all__ = [
    "PeriodicProblem",
    "duffing_example",
    "mathieu_example",
    "parametric_duffing_example",
    "chain_example",
    "problem_from_oscillator_file",
]


@dataclass(frozen=True, eq=False)
class PeriodicProblem:
    """A first-order ODE x' = f(t, x, p) with periodic (or no) explicit time dependence.

    Parameters
    ----------
    rhs : casadi.Function
        ``rhs(t, x, p) -> xdot`` (scalar t, x of length ``nx``, p of length ``len(param_names)``).
    nx : int
        Number of states.
    param_names : tuple of str
        Names of the entries of p.
    params : Mapping[str, float]
        Default parameter values.
    frequency : str or None
        Name of the excitation-frequency parameter Omega; None for an autonomous system.
    subharmonic : int
        m in ``T = 2 pi m / Omega`` (1: the response has the forcing period).
    state_names : tuple of str
        Names of the states.
    unfolding : casadi.Function or None
        ``g(x) -> vector``: the unfolding term ``mu g(x)`` added for conservative systems so that
        their families of periodic orbits (nonlinear normal modes) are regular solutions.
    ndof : int or None
        For second-order systems, the number of coordinates q (x = [q, q']).
    name : str
        Short description.
    torus_rhs : casadi.Function or None
        ``f(theta, x, p)`` with the explicit time dependence written through the hypertimes
        ``theta_j = Omega_j t`` of ``torus_frequencies`` (two incommensurate excitation
        frequencies: quasi-periodic harmonic balance, :mod:`.quasi_periodic`).
    torus_frequencies : tuple of str
        Names of the parameters Omega_0, Omega_1 of the torus.
    expressions : tuple or None
        ``(rhs, t, states, params)`` as SymPy objects when the problem came from equations (oscillator
        files): used only to name the term of an equation that gives a non-finite value.
    """

    rhs: ca.Function
    nx: int
    param_names: tuple[str, ...]
    params: Mapping[str, float] = field(default_factory=dict)
    frequency: str | None = None
    subharmonic: int = 1
    state_names: tuple[str, ...] = ()
    unfolding: ca.Function | None = None
    ndof: int | None = None
    name: str = "problem"
    torus_rhs: ca.Function | None = None
    torus_frequencies: tuple[str, ...] = ()
    expressions: tuple | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        p: list[str] = []
        if not isinstance(self.rhs, ca.Function):
            p.append(f"PeriodicProblem.rhs = {type(self.rhs).__name__}: must be a casadi.Function")
        if not (isinstance(self.nx, (int, np.integer)) and self.nx >= 1):
            p.append(f"PeriodicProblem.nx = {self.nx!r}: must be an integer >= 1")
        names = tuple(self.param_names)
        object.__setattr__(self, "param_names", names)
        if len(set(names)) != len(names):
            p.append(f"PeriodicProblem.param_names = {names!r}: names must be unique")
        if self.frequency is not None and self.frequency not in names:
            p.append(f"PeriodicProblem.frequency = {self.frequency!r}: must be one of {names!r} or None")
        if not (isinstance(self.subharmonic, (int, np.integer)) and self.subharmonic >= 1):
            p.append(f"PeriodicProblem.subharmonic = {self.subharmonic!r}: must be an integer >= 1")
        unknown = set(self.params) - set(names)
        if unknown:
            p.append(f"PeriodicProblem.params has unknown names {sorted(unknown)!r}; allowed {names!r}")
        missing = set(names) - set(self.params)
        if missing:
            p.append(f"PeriodicProblem.params lacks values for {sorted(missing)!r}")
        for k, v in self.params.items():
            if not np.isfinite(float(v)):
                p.append(f"PeriodicProblem.params[{k!r}] = {v!r}: must be finite")
        if isinstance(self.rhs, ca.Function) and not p:
            if self.rhs.n_in() != 3 or self.rhs.size1_in(1) != self.nx or self.rhs.nnz_in(2) != len(names):
                p.append(
                    f"PeriodicProblem.rhs has inputs {[self.rhs.size_in(i) for i in range(self.rhs.n_in())]}: "
                    f"need (t: 1x1, x: {self.nx}x1, p: {len(names)}x1)"
                )
        if p:
            raise DesignError(p)
        object.__setattr__(self, "params", {k: float(v) for k, v in self.params.items()})
        if not self.state_names:
            object.__setattr__(self, "state_names", tuple(f"x{i}" for i in range(self.nx)))

    # ------------------------------------------------------------------ helpers
    @property
    def autonomous(self) -> bool:
        """True when there is no excitation frequency (free period)."""
        return self.frequency is None

    def index(self, name: str) -> int:
        """Position of parameter ``name`` in p."""
        try:
            return self.param_names.index(name)
        except ValueError:
            raise DesignError(f"parameter {name!r} is not a parameter of {self.name}; allowed {self.param_names!r}") from None

    def param_vector(self, overrides: Mapping[str, float] | None = None) -> np.ndarray:
        """Parameter vector p with ``overrides`` applied (names checked)."""
        vals = dict(self.params)
        for k, v in (overrides or {}).items():
            self.index(k)
            vals[k] = float(v)
        return np.array([vals[k] for k in self.param_names], dtype=float)

    def period(self, p: Sequence[float] | np.ndarray | None = None) -> float:
        """Response period ``2 pi m / Omega`` of a forced problem."""
        if self.frequency is None:
            raise DesignError(f"{self.name} is autonomous: its period is an unknown, not a function of p")
        pv = self.param_vector() if p is None else np.asarray(p, dtype=float)
        om = pv[self.index(self.frequency)]
        if not om > 0:
            raise DesignError(f"excitation frequency {self.frequency} = {om!r}: must be > 0")
        return float(2.0 * np.pi * self.subharmonic / om)

    def check_frequency(self, params: Mapping[str, float] | None = None, parameter: str | None = None,
                        lam_range: Sequence[float] | None = None) -> None:
        """Refuse a non-positive excitation frequency (the period ``2 pi m / Omega`` needs Omega > 0).

        Checks the value of :attr:`frequency` in ``params`` and, when ``parameter`` is the frequency,
        every end of ``lam_range``.  Raises :class:`DesignError` naming the value.
        """
        if self.frequency is None:
            return
        if parameter == self.frequency and lam_range is not None:
            bad = [v for v in lam_range if not float(v) > 0]
            if bad:
                raise DesignError(
                    f"range of the excitation frequency {self.frequency} = {tuple(lam_range)!r}: {bad[0]!r} is not "
                    f"> 0; the period 2 pi/{self.frequency} needs a positive frequency (a negative one is the "
                    "same orbit mirrored in time, zero has no period)",
                    hint=f"continue over a positive interval, e.g. {abs(float(bad[0])) or 0.05:g}:...")
            return
        om = float(self.param_vector(params)[self.index(self.frequency)])
        if not om > 0:
            raise DesignError(f"excitation frequency {self.frequency} = {om!r}: must be > 0 (period 2 pi/{self.frequency})")

    def with_params(self, **values: float) -> "PeriodicProblem":
        """A copy with other default parameter values."""
        for k in values:
            self.index(k)
        return replace(self, params={**self.params, **{k: float(v) for k, v in values.items()}})

    def with_subharmonic(self, m: int) -> "PeriodicProblem":
        """A copy whose response period is m forcing periods."""
        return replace(self, subharmonic=int(m))

    def __str__(self) -> str:
        kind = "autonomous" if self.autonomous else f"forced, Omega = {self.frequency}, T = 2 pi {self.subharmonic}/Omega"
        ps = ", ".join(f"{k}={v:g}" for k, v in self.params.items())
        return f"PeriodicProblem '{self.name}': {self.nx} states, {kind}; params: {ps}"

    # ------------------------------------------------------------- constructors
    @classmethod
    def from_casadi(
        cls,
        f: ca.Function | ca.SX | ca.MX,
        nx: int,
        param_names: Sequence[str],
        *,
        t: ca.SX | None = None,
        x: ca.SX | None = None,
        p: ca.SX | None = None,
        params: Mapping[str, float] | None = None,
        frequency: str | None = None,
        subharmonic: int = 1,
        state_names: Sequence[str] = (),
        unfolding: ca.Function | None = None,
        name: str = "problem",
    ) -> "PeriodicProblem":
        """Build a problem from a CasADi Function ``(t, x, p) -> xdot`` or an expression in t, x, p.

        Examples
        --------
        >>> import casadi as ca
        >>> t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("p", 2)
        >>> f = ca.vertcat(x[1], -x[0] - p[0] * x[1] + ca.cos(p[1] * t))
        >>> pr = PeriodicProblem.from_casadi(f, 2, ["c", "Omega"], t=t, x=x, p=p,
        ...                                  params={"c": 0.1, "Omega": 1.0}, frequency="Omega")
        >>> round(pr.period(), 6)
        6.283185
        """
        if not isinstance(f, ca.Function):
            if t is None or x is None or p is None:
                raise DesignError("from_casadi: an expression needs its symbols t=, x= and p=")
            f = ca.Function("rhs", [t, x, p], [f], ["t", "x", "p"], ["xdot"])
        return cls(f, int(nx), tuple(param_names), dict(params or {}), frequency, subharmonic,
                   tuple(state_names), unfolding, None, name)

    @classmethod
    def from_second_order(
        cls,
        M: np.ndarray,
        C: np.ndarray,
        K: np.ndarray,
        *,
        nonlinear: Callable[[ca.SX, ca.SX, ca.SX, dict[str, ca.SX]], Any] | None = None,
        forcing: Sequence[tuple[Any, np.ndarray, np.ndarray]] = (),
        parametric: Sequence[tuple[Any, np.ndarray, np.ndarray]] = (),
        params: Mapping[str, float] | None = None,
        frequency: str | None = "Omega",
        subharmonic: int = 1,
        coordinate_names: Sequence[str] = (),
        name: str = "second-order system",
        torus: Sequence[str] = (),
    ) -> "PeriodicProblem":
        """First-order form of ``M q'' + C q' + K(t) q + f_nl(q, q', t, p) = F(t)`` (Eqs. (36)-(37)).

        Parameters
        ----------
        M, C, K : array_like (n, n)
            Mass, damping and constant stiffness K0 matrices.
        nonlinear : callable, optional
            ``f_nl(q, v, t, p) -> n-vector`` of CasADi SX (e.g. polynomial terms); ``p`` is a dict of
            parameter symbols by name.
        forcing : sequence of (nu, Fc, Fs)
            ``F(t) = sum Fc cos(nu t) + Fs sin(nu t)``.  ``nu`` is a float (multiple of the frequency
            parameter), a parameter name (that frequency), or ``(factor, name)``.  ``Fc``/``Fs`` are
            n-vectors; an entry may be scaled by a parameter with ``(name, vector)``.
        parametric : sequence of (nu, Kc, Ks)
            ``K(t) = K0 + sum Kc cos(nu t) + Ks sin(nu t)``, ``nu`` as for ``forcing``; ``Kc``/``Ks`` may be
            ``(name, matrix)`` to scale by a parameter.
        params : Mapping[str, float]
            Parameter values (must contain ``frequency`` unless it is None).
        frequency : str or None
            Name of the excitation frequency defining the period.
        torus : (str, str), optional
            Two incommensurate frequency parameters; every ``nu`` must then be ``(k, name)`` or a name
            among them (or a float multiple of ``frequency``, itself one of them), and the hypertime
            form ``torus_rhs(theta, x, p)`` is built for quasi-periodic harmonic balance.
        """
        Mm, Cm, Km, Minv = _checked_matrices(M, C, K)
        n = Mm.shape[0]
        params = dict(params or {})
        if frequency is not None and frequency not in params:
            raise DesignError(f"from_second_order: params lacks the frequency parameter {frequency!r}")
        names = tuple(params)
        torus = tuple(torus)
        sym = _SecondOrderTerms(n, names, frequency, torus)
        if torus and (len(torus) != 2 or any(f not in sym.psym for f in torus)):
            raise DesignError(f"from_second_order: torus = {torus!r}: need two parameter names of {names!r}")
        terms = (Mm, Cm, Km, Minv, forcing, parametric, nonlinear)
        t, x, p, th = sym.t, sym.x, sym.p, sym.th
        rhs = ca.Function("rhs", [t, x, p], [sym.build(False, *terms)], ["t", "x", "p"], ["xdot"])
        trhs = (ca.Function("torus_rhs", [th, x, p], [sym.build(True, *terms)], ["theta", "x", "p"], ["xdot"])
                if torus else None)
        unf = ca.Function("unfolding", [x], [ca.vertcat(ca.SX.zeros(n), sym.v)], ["x"], ["g"])
        cn = tuple(coordinate_names) or tuple(f"q{i}" for i in range(n))
        states = cn + tuple(f"{c}_dot" for c in cn)
        return cls(rhs, 2 * n, names, params, frequency, subharmonic, states, unf, n, name, trhs, torus)


def _checked_matrices(M, C, K):
    """M, C, K as float (n, n) arrays (shapes and finiteness checked) and M^-1."""
    Mm, Cm, Km = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (M, C, K))
    n = Mm.shape[0]
    probs = []
    for nm, a in (("M", Mm), ("C", Cm), ("K", Km)):
        if a.shape != (n, n):
            probs.append(f"from_second_order: {nm} has shape {a.shape}; need ({n}, {n})")
        elif not np.all(np.isfinite(a)):
            probs.append(f"from_second_order: {nm} has non-finite entries")
    if probs:
        raise DesignError(probs)
    try:
        Minv = np.linalg.inv(Mm)
    except np.linalg.LinAlgError:
        raise DesignError("from_second_order: M is singular; need an invertible mass matrix") from None
    return Mm, Cm, Km, Minv


class _SecondOrderTerms:
    """Symbols of :meth:`PeriodicProblem.from_second_order` (t, x = [q; v], p by name, the hypertime
    phases theta) and the first-order right-hand side built from them."""

    def __init__(self, n: int, names: tuple[str, ...], frequency: str | None, torus: tuple[str, ...]) -> None:
        self.n, self.names, self.frequency, self.torus = n, names, frequency, torus
        self.t = ca.SX.sym("t")
        self.x = ca.SX.sym("x", 2 * n)
        self.p = ca.SX.sym("p", len(names))
        self.th = ca.SX.sym("theta", 2)
        self.psym = {k: self.p[i] for i, k in enumerate(names)}
        self.q, self.v = self.x[:n], self.x[n:]

    def freq(self, nu: Any) -> Any:
        """The frequency symbol of ``nu`` (a parameter name, ``(factor, name)`` or a multiple of the
        frequency parameter)."""
        if isinstance(nu, str):
            if nu not in self.psym:
                raise DesignError(f"from_second_order: frequency {nu!r} is not a parameter; allowed {self.names!r}")
            return self.psym[nu]
        if isinstance(nu, tuple):
            return float(nu[0]) * self.freq(nu[1])
        if self.frequency is None:
            raise DesignError("from_second_order: a numeric nu needs a frequency parameter")
        return float(nu) * self.psym[self.frequency]

    def scaled(self, a: Any, shape: tuple[int, ...]) -> Any:
        """A constant vector / matrix, or ``(name, array)`` scaled by that parameter."""
        if isinstance(a, tuple):
            nm, arr = a
            if nm not in self.psym:
                raise DesignError(f"from_second_order: scale {nm!r} is not a parameter; allowed {self.names!r}")
            return self.psym[nm] * ca.DM(np.asarray(arr, dtype=float).reshape(shape))
        return ca.DM(np.asarray(a, dtype=float).reshape(shape))

    def phase(self, nu: Any, hyper: bool) -> Any:
        """``nu t``, or on the torus ``k theta_j`` (``nu = (k, name)`` with name the j-th torus frequency)."""
        if not hyper:
            return self.freq(nu) * self.t
        if isinstance(nu, str):
            nu = (1.0, nu)
        elif not isinstance(nu, tuple):
            nu = (float(nu), self.frequency)
        fac, nm = float(nu[0]), nu[1]
        if nm not in self.torus:
            raise DesignError(f"from_second_order: frequency {nm!r} is not one of torus = {self.torus!r}")
        return fac * self.th[self.torus.index(nm)]

    def build(self, hyper: bool, Mm, Cm, Km, Minv, forcing, parametric, nonlinear) -> Any:
        """``[v; M^-1 (F(t) - C v - K(t) q - f_nl)]`` (in hypertime when ``hyper``)."""
        n, q, v = self.n, self.q, self.v
        Ft = ca.SX.zeros(n)
        for nu, Fc, Fs in forcing:
            ph = self.phase(nu, hyper)
            Ft += self.scaled(Fc, (n, 1)) * ca.cos(ph) + self.scaled(Fs, (n, 1)) * ca.sin(ph)
        Kt = ca.SX(ca.DM(Km))
        for nu, Kc, Ks in parametric:
            ph = self.phase(nu, hyper)
            Kt += self.scaled(Kc, (n, n)) * ca.cos(ph) + self.scaled(Ks, (n, n)) * ca.sin(ph)
        force = Ft - ca.mtimes(ca.DM(Cm), v) - ca.mtimes(Kt, q)
        if nonlinear is not None:
            raw = nonlinear(q, v, self.t, self.psym)
            fnl = ca.vec(ca.vertcat(*raw) if isinstance(raw, (list, tuple)) else ca.SX(raw))
            if fnl.numel() != n:
                raise DesignError(f"from_second_order: nonlinear returned {fnl.numel()} entries; need {n}")
            if hyper and ca.depends_on(fnl, self.t):
                raise DesignError("from_second_order: with torus=, nonlinear terms must not depend on t")
            force -= fnl
        return ca.vertcat(v, ca.mtimes(ca.DM(Minv), force))


def duffing_example(
    damping: float = 0.05,
    stiffness: float = 1.0,
    alpha: float = 0.1,
    force: float = 0.18,
    Omega: float = 0.5,
) -> PeriodicProblem:
    """The NLvib Duffing benchmark ``q'' + c q' + k q + alpha q^3 = F cos(Omega t)``.

    Parameters ``c, k, alpha, F, Omega`` are all continuation parameters.
    """
    params = {"c": damping, "k": stiffness, "alpha": alpha, "F": force, "Omega": Omega}
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("p", 5)
    c, k, a, F, Om = (p[i] for i in range(5))
    f = ca.vertcat(x[1], -c * x[1] - k * x[0] - a * x[0] ** 3 + F * ca.cos(Om * t))
    rhs = ca.Function("rhs", [t, x, p], [f], ["t", "x", "p"], ["xdot"])
    unf = ca.Function("unfolding", [x], [ca.vertcat(0, x[1])], ["x"], ["g"])
    return PeriodicProblem(rhs, 2, tuple(params), params, "Omega", 1, ("q", "q_dot"), unf, 1, "Duffing")


def mathieu_example(
    delta: float = 1.0,
    epsilon: float = 0.1,
    damping: float = 0.0,
    alpha: float = 0.0,
    Omega: float = 2.0,
) -> PeriodicProblem:
    """Damped nonlinear Mathieu equation ``u'' + c u' + (delta + 2 eps cos(Omega t)) u + alpha u^3 = 0``.

    With ``Omega = 2`` and ``c = alpha = 0`` this is the Mathieu equation of Nayfeh & Mook §5.2
    (period pi).
    """
    params = {"delta": delta, "epsilon": epsilon, "c": damping, "alpha": alpha, "Omega": Omega}
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("p", 5)
    d, e, c, a, Om = (p[i] for i in range(5))
    f = ca.vertcat(x[1], -c * x[1] - (d + 2 * e * ca.cos(Om * t)) * x[0] - a * x[0] ** 3)
    rhs = ca.Function("rhs", [t, x, p], [f], ["t", "x", "p"], ["xdot"])
    unf = ca.Function("unfolding", [x], [ca.vertcat(0, x[1])], ["x"], ["g"])
    return PeriodicProblem(rhs, 2, tuple(params), params, "Omega", 1, ("u", "u_dot"), unf, 1, "Mathieu")


def parametric_duffing_example(
    damping: float = 0.02, h: float = 0.1, alpha: float = 0.1, Omega: float = 1.9
) -> PeriodicProblem:
    """Parametrically excited Duffing ``q'' + c q' + (1 + h cos(Omega t)) q + alpha q^3 = 0``."""
    return mathieu_example(delta=1.0, epsilon=h / 2, damping=damping, alpha=alpha, Omega=Omega)


def chain_example(
    ndof: int = 24,
    *,
    mass: float = 1.0,
    stiffness: float = 1.0,
    damping: float = 0.02,
    parametric: float = 0.1,
    cubic: float = 0.05,
    forcing: Sequence[float] = (0.05, 0.02, 0.01),
    Omega: float = 0.3,
    Omega0_factor: float = 2.0,
) -> PeriodicProblem:
    """Synthetic chain of masses and springs (a stand-in for the 24-DOF motor-linkage model).

    Fixed-free chain with ``K(t) = K0 + K1 cos(Omega0 t)`` (``Omega0 = Omega0_factor * Omega``,
    ``K1 = parametric * K0``), cubic springs between neighbours, Rayleigh damping ``C = damping K0``
    and forcing at ``k Omega`` (k = 1, 2, ...) on the last mass with the amplitudes ``forcing``.
    """
    if ndof < 1:
        raise DesignError(f"chain_example: ndof = {ndof!r}: must be >= 1")
    n = ndof
    K0 = np.zeros((n, n))
    for i in range(n):
        K0[i, i] += stiffness
        if i + 1 < n:
            K0[i, i] += stiffness
            K0[i + 1, i + 1] += 0.0
            K0[i, i + 1] -= stiffness
            K0[i + 1, i] -= stiffness
    M = mass * np.eye(n)
    C = damping * K0 + damping * 0.1 * M

    def fnl(q, v, t, p):
        ext = ca.vertcat(0, q)  # ground, q0..q_{n-1}
        dq = ext[1:] - ext[:-1]  # spring elongations
        s = p["kappa"] * dq**3
        return s - ca.vertcat(s[1:], 0) if n > 1 else s  # (CasADi's s[1:] of a 1 x 1 is not empty)

    forcing_terms = []
    for k, amp in enumerate(forcing, start=1):
        Fc = np.zeros(n)
        Fc[-1] = amp
        forcing_terms.append((float(k), Fc, np.zeros(n)))
    return PeriodicProblem.from_second_order(
        M, C, K0, nonlinear=fnl, forcing=forcing_terms,
        parametric=[(Omega0_factor, parametric * K0, np.zeros((n, n)))],
        params={"Omega": Omega, "kappa": cubic}, frequency="Omega", name=f"{n}-DOF chain",
    )


def _time_arguments(rhs, t) -> list:
    """Arguments of the trigonometric functions of ``rhs`` that depend on t."""
    import sympy as sp

    args = []
    for e in rhs:
        for fn in e.atoms(sp.cos, sp.sin):
            if fn.args[0].has(t):
                args.append(fn.args[0])
    return args


def _excitation(path, rhs, t, names: list[str], frequency: str | None):
    """``(frequency name or None, numeric fundamental frequency or None)`` of an oscillator file.

    Autonomous (no t at all): ``(None, None)``.  A parameter frequency: the parameter ``frequency``,
    else ``Omega`` or the single parameter in ``d(arg)/dt`` of the trigonometric arguments.  Numeric
    frequencies only (e.g. ``cos(2*t)``): their fundamental (rational gcd) ``w0``.
    """
    import sympy as sp

    args = _time_arguments(rhs, t)
    dummy = sp.Dummy("phase")
    for e in rhs:
        rest = e.replace(lambda a: isinstance(a, (sp.cos, sp.sin)) and a.args[0].has(t),
                         lambda a: a.func(dummy))
        if rest.has(t):
            raise DesignError(f"{path}: the equations depend on t outside cos/sin ({sp.sstr(e)}); "
                              "only periodic excitation cos(k t), sin(k t) is supported")
    if frequency is not None and frequency in names:
        return frequency, None  # named by the caller (also on an autonomous file: backbone() drops it)
    if not args:
        if frequency is not None:
            raise DesignError(f"{path}: frequency {frequency!r} is not a parameter, and the equations do not "
                              f"depend on t (autonomous system); parameters are {names}; pass frequency=None")
        return None, None
    rates = []
    for a in args:
        r = sp.simplify(sp.diff(a, t))
        if r.has(t):
            raise DesignError(f"{path}: trigonometric argument {a} is not linear in t")
        rates.append(r)
    cands = sorted({str(s) for r in rates for s in r.free_symbols if str(s) in names})
    if not cands:
        try:
            rat = [sp.nsimplify(r, rational=True) for r in rates]
        except (TypeError, ValueError):
            rat = []
        if not rat or not all(r.is_Rational and r != 0 for r in rat):
            raise DesignError(f"{path}: excitation frequencies {sorted(set(map(str, rates)))} are not commensurate "
                              "rational numbers; name a frequency parameter in the file (e.g. cos(Omega*t))")
        w0 = rat[0]
        for r in rat[1:]:
            w0 = sp.gcd(w0, r)
        return frequency, float(abs(w0))
    if frequency is not None:
        raise DesignError(f"{path}: frequency {frequency!r} is not a parameter; parameters are {names}")
    if "Omega" in cands:
        name = "Omega"
    elif len(cands) != 1:
        raise DesignError(f"{path}: cannot tell the excitation frequency (candidates {cands}); pass frequency=NAME")
    else:
        name = cands[0]
    sym = next(s for r in rates for s in r.free_symbols if str(s) == name)
    for r in rates:  # every excitation a harmonic k Omega (k rational) of the one frequency
        q = sp.nsimplify(sp.simplify(r / sym), rational=True)
        if not (q.is_Rational and q != 0):
            raise DesignError(f"{path}: excitation frequency {r} is not a rational multiple of {name}: the "
                              "response is not periodic in 2 pi/" + name)
        if q.q != 1:
            raise DesignError(f"{path}: excitation frequency {r} is a fraction of {name}; write the file with "
                              f"the fundamental frequency as {name}")
    return name, None


def problem_from_oscillator_file(path, *, frequency: str | None = None, params: Mapping[str, float] | None = None,
                                 ) -> PeriodicProblem:
    """A PeriodicProblem from an oscillator TOML file (:func:`motorlink.equations.load_oscillator_file`).

    The first-order form ``x' = f(t, x, p)`` is exported to CasADi through
    :func:`motorlink.symbolic.to_casadi.sympy_to_casadi`.  Three kinds of files:

    * forced with a frequency PARAMETER (``cos(Omega*t)``): ``frequency`` names it; by default
      ``Omega`` if it multiplies t, else the single parameter multiplying t inside cos/sin;
    * forced with a NUMERIC frequency (``cos(2*t)``, Mathieu): the fundamental ``w0`` (rational gcd
      of the numbers multiplying t) becomes the excitation-frequency parameter ``frequency``
      (default ``Omega``, or ``Omega_t`` if ``Omega`` is taken) with the fixed default value ``w0``,
      each argument ``k t`` being written ``(k/w0) Omega t``: the equation is unchanged at the
      default, the period is ``2 pi / w0``;
    * AUTONOMOUS (no t in the equations, ``frequency=None``: free oscillators such as the Duffing
      backbone): an autonomous problem (free period and phase condition in collocation;
      :func:`backbone` for conservative systems, a limit-cycle branch with
      ``CollocationDiscretization(problem, name)`` otherwise).  A ``frequency`` that names a
      parameter is still honoured (a "forced" problem whose rhs ignores it; :func:`backbone` makes
      it autonomous again), as before.

    Parameters without a value (e.g. ``Omega`` defined only by a resonance relation) get ``params``
    values or 1.0.

    Raises
    ------
    DesignError
        Unknown parameter names, t outside cos/sin, incommensurate numeric frequencies, or an
        ambiguous frequency parameter.
    """
    import sympy as sp

    from motorlink.equations import load_oscillator_file
    from motorlink.symbolic.to_casadi import sympy_to_casadi

    osc = load_oscillator_file(path)
    t, states, rhs, psyms = osc.first_order()
    names = [str(s) for s in psyms]
    rhs = list(rhs)
    psyms = list(psyms)
    frequency, w0 = _excitation(path, rhs, t, names, frequency)
    vals = {n: float(osc.parameters.get(n, 1.0)) for n in names}
    if w0 is not None:  # numeric excitation frequency: a parameter with the fixed value w0
        frequency = frequency or ("Omega" if "Omega" not in names else "Omega_t")
        if frequency in names:
            raise DesignError(f"{path}: frequency = {frequency!r} is already a parameter that does not multiply t; "
                              f"choose another name for the numeric excitation frequency {w0:g}")
        om = sp.Symbol(frequency, positive=True)
        w0r = sp.nsimplify(w0, rational=True)

        def scaled(a):  # k t -> (k / w0) Omega t
            return a.func(a.args[0].subs(t, om * t / w0r))
        rhs = [e.replace(lambda a: isinstance(a, (sp.cos, sp.sin)) and a.args[0].has(t), scaled) for e in rhs]
        psyms.append(om)
        names.append(frequency)
        vals[frequency] = w0
    for k, v in (params or {}).items():
        if k not in vals:
            raise DesignError(f"parameter {k!r} is not in {path}; parameters are {names}")
        vals[k] = float(v)
    f = sympy_to_casadi("rhs", [sp.Matrix(rhs)], [t, list(states), psyms], ["t", "x", "p"], ["xdot"])
    n = len(states) // 2
    x = ca.SX.sym("x", len(states))
    unf = ca.Function("unfolding", [x], [ca.vertcat(ca.SX.zeros(n), x[n:])], ["x"], ["g"])
    return PeriodicProblem(f, len(states), tuple(names), vals, frequency, 1, tuple(str(s) for s in states), unf, n,
                           str(path), expressions=(tuple(rhs), t, tuple(states), tuple(psyms)))
