"""Every script in examples/ runs to the end (issue 14: an example that crashed with an
ImportError after a rename went unnoticed).

Each example is run as a user would run it (a fresh interpreter, ``python examples/X.py``),
with its lightest settings and its figures written to a temporary folder (the run starts early,
in the background: tests/background_runs.py), and must exit 0
and write the figures it announces, and the numbers it prints must agree with an independent
reference (:data:`CHECKS`).
"""
from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import pytest
from scipy.optimize import brentq

from motorlink.design import paper_design

import background_runs
from figure_checks import assert_png
from golden import golden

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))

#: Extra arguments per example (the lightest settings) and figures it must write.
ARGS = {
    "paper_example.py": (["paper-1links", "--quick"], ["material.png", "frequencies.png", "mms_cases.png",
                                                       "time_response.png"]),
    "numeric_duffing.py": ([], ["duffing_frc.png", "duffing_time.png", "parametric_duffing.png"]),
}


def test_every_example_is_listed():
    """A new example must be added to ARGS (so that it is run with known settings)."""
    assert EXAMPLES, "no examples found"
    assert sorted(p.name for p in EXAMPLES) == sorted(ARGS)


def _numbers(pattern: str, text: str) -> list[tuple[float, ...]]:
    """Every match of ``pattern`` in ``text`` as a tuple of floats (one per group)."""
    found = [tuple(float(g) for g in (m if isinstance(m, tuple) else (m,))) for m in re.findall(pattern, text)]
    assert found, f"the output has no line matching {pattern!r}"
    return found


def check_numeric_duffing(out: str) -> None:
    """The printed numbers of numeric_duffing.py against one-harmonic balance, worked out here.

    Duffing q'' + c q' + q + alpha q^3 = F cos(Omega t), c = 0.05, alpha = 0.1, F = 0.18: with q = a cos,
    the peak lies on the backbone Omega^2 = 1 + 3/4 alpha a^2 where c Omega a = F, so Omega_p^4 - Omega_p^2 =
    3/4 alpha F^2/c^2; the higher harmonics shift it by a few 1e-3 (hence 1 %). Damped Mathieu
    q'' + c q' + (1 + h cos(Omega t)) q, c = 0.02, h = 0.1: q = a cos + b sin(Omega t/2) gives the first
    instability tongue (1 - nu^2)^2 = h^2/4 - c^2 nu^2, nu = Omega/2, accurate to O(h^2) (hence 1e-3).
    """
    c, alpha, F = 0.05, 0.1, 0.18
    w2 = (1 + math.sqrt(1 + 3 * alpha * F**2 / c**2)) / 2
    omega_p, a_p = math.sqrt(w2), F / (c * math.sqrt(w2))
    (amp, at), (amp_hb, at_hb) = _numbers(r"peak of q: amplitude ([0-9.]+) at ([0-9.]+)", out)[:2]
    assert amp == pytest.approx(a_p, rel=0.01) and at == pytest.approx(omega_p, rel=0.01)
    assert (amp_hb, at_hb) == pytest.approx((amp, at), rel=1e-6)  # collocation and harmonic balance agree
    ((top, a_max),) = _numbers(r"frequency 1 \.\. ([0-9.]+), max amplitude ([0-9.]+)", out)
    assert top == pytest.approx(math.sqrt(1 + 0.75 * alpha * a_max**2), rel=0.01)
    ((w1, s1),) = _numbers(r"([0-9.]+) rad/s +amplitude ([0-9.]+) +\[Omega\]", out)
    ((w3, _),) = _numbers(r"([0-9.]+) rad/s +amplitude ([0-9.]+) +\[3\*Omega\]", out)
    assert w3 == pytest.approx(3 * w1, rel=1e-4) and s1 == pytest.approx(amp, rel=0.01)
    c, h = 0.02, 0.1
    nu = [math.sqrt(brentq(lambda v: (1 - v) ** 2 - h**2 / 4 + c**2 * v, lo, hi)) for lo, hi in ((0.8, 1.0), (1.0, 1.2))]
    doubling = sorted(x for (x,) in _numbers(r"period_doubling at ([0-9.]+)", out))
    assert doubling == pytest.approx([2 * nu[0], 2 * nu[1]], rel=1e-3)


def check_paper_example(out: str) -> None:
    """The printed numbers of paper_example.py (paper-1links) against closed forms evaluated here.

    * the UD lamina: Chamis (1983) from the preset's T300/epoxy constituents, E11 = V Ef1 + (1 - V) Em,
      E22, G12, G23 = Mm/(1 - sqrt(V)(1 - Mm/Mf)), nu12 = V nuf12 + (1 - V) num, to the 4 digits printed;
    * the speeds: Omega1 = 288 rpm = 4.8 Hz, Omega0 = 50 Hz (paper Section 4);
    * every super-harmonic row k*Omega1 - omega_r of the resonance table: the excitation printed is k Omega1;
      the detunings of Section 7 equal 10 Omega1 - f1 and Omega0 - Omega1 - f1
      with f1 from the printed modal table, and the primary-resonance peak sits at Omega1 = f1/10;
    * the modal table's f_r at crank angle 0: the golden values (tests/data/golden.toml; regression only).
    """
    d = paper_design("1-links")
    fib, mat, V = d.linkage.crank.material.fibre, d.linkage.crank.material.matrix, 0.6
    chamis = lambda mf, mm: mm / (1 - math.sqrt(V) * (1 - mm / mf))  # noqa: E731
    Em = mat.youngs_modulus
    expected = {"E11": V * fib.longitudinal_modulus + (1 - V) * Em, "E22": chamis(fib.transverse_modulus, Em),
                "G12": chamis(fib.shear_modulus_12, mat.shear_modulus),
                "G23": chamis(fib.shear_modulus_23, mat.shear_modulus)}
    for name, value in expected.items():
        ((shown,),) = _numbers(rf"\b{name} = ([0-9.]+) GPa", out)
        assert shown == pytest.approx(value / 1e9, abs=0.051 * 10 ** (math.floor(math.log10(value / 1e9)) - 2)), name
    ((nu12,),) = _numbers(r"nu12 = ([0-9.]+)", out)
    assert nu12 == pytest.approx(V * fib.poisson_12 + (1 - V) * mat.poisson, abs=5e-3)
    assert _numbers(r"Omega1 = ([0-9.]+) rpm \(([0-9.]+) Hz\), Omega0 = ([0-9.]+) Hz", out) == [(288.0, 4.8, 50.0)]
    W1, W0 = 4.8, 50.0
    f = _numbers(r"\n +(\d) +([0-9.]+) +0\.0[0-9]+ ", out)
    f1 = dict(f)[1.0]
    assert [v for _, v in f] == pytest.approx(golden("modal.frequencies_hz_at_crank_angle_0")["value"]["1-links"],
                                              abs=5e-4)
    sigmas = _numbers(r"sigma at the operating speed ([+-][0-9.]+) Hz:", out)
    assert sigmas[0][0] == pytest.approx(10 * W1 - f1, abs=1.5e-3)
    assert sigmas[1][0] == pytest.approx(W0 - W1 - f1, abs=1.5e-3)
    ((at,), *_) = _numbers(r"peak modal amplitude [0-9.e+-]+ at Omega1 = ([0-9.]+) Hz", out)
    assert at == pytest.approx(f1 / 10, abs=1e-3)
    for expr, excitation in _numbers(r"\n +\d+ +\d+ +super-harmonic +(\d+)\*Omega1 - omega\d+ +\S+ +([0-9.]+)",
                                     out):
        assert excitation == pytest.approx(expr * W1, abs=1e-3)


#: Checks of the printed numbers, per example (independent references in each docstring).
CHECKS = {"numeric_duffing.py": check_numeric_duffing, "paper_example.py": check_paper_example}


def _job(script: Path) -> background_runs.Job:
    """``python examples/X.py ARGS --out FOLDER`` in FOLDER, started early (tests/background_runs.py);
    paper_example.py reads the session's element models, numeric_duffing.py none."""
    args = ARGS.get(script.name, ([], []))[0]
    return background_runs.job(f"examples/{script.name}", lambda folder: [sys.executable, str(script), *args,
                                                                          "--out", str(folder)],
                               needs_element_models=script.name != "numeric_duffing.py", timeout=600)


JOBS = {p.name: _job(p) for p in EXAMPLES}


@pytest.mark.parametrize("script", [pytest.param(p, marks=pytest.mark.background(f"examples/{p.name}"))
                                    for p in EXAMPLES], ids=[p.name for p in EXAMPLES])
def test_example_runs(script: Path):
    figures = ARGS[script.name][1]
    job = JOBS[script.name]
    proc = job.result()  # a fresh interpreter, cwd and --out its own folder, MPLBACKEND=Agg, one BLAS thread
    tmp_path = job.folder
    assert proc.returncode == 0, f"{script.name} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-5000:]}"
    missing = [f for f in figures if not (tmp_path / f).is_file()]
    assert not missing, f"{script.name} did not write {missing}; wrote {sorted(p.name for p in tmp_path.iterdir())}"
    for figure in figures:
        assert_png(tmp_path / figure)
    CHECKS[script.name](proc.stdout)
