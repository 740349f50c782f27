"""SymPy -> CasADi export, disk cache and LaTeX.

Reference for the export: the SymPy expressions themselves evaluated independently with
``sympy.lambdify`` (numpy, mpmath-free) and ``evalf`` at random inputs (1e-12 relative).
"""
from __future__ import annotations

import json
import os

import numpy as np
import pytest
import sympy as sp

from motorlink.errors import DerivationError
from motorlink.symbolic import clear_memory_cache, element_models, matrix_entries_latex, sympy_to_casadi
from motorlink.symbolic import cache as mcache
from motorlink.symbolic import models as symbolic_models
from motorlink.symbolic.beam_element import beam_symbols
from motorlink.symbolic.motor_element import motor_symbols


@pytest.fixture(scope="module")
def em():
    """The paper's element models from the session's cache (tests/conftest.py: derived once)."""
    return element_models()


def _exports(em):
    B, M = beam_symbols(), motor_symbols()
    mag = list(M.magnetic_parameters)
    timed = [M.t] + mag + [M.omega0, M.s]
    state = [M.t, M.q[0], M.q[1]] + mag + [M.omega0, M.s]
    r = em.sympy
    return [
        (em.beam.mass, [r["m2"]], [B.length, B.mass_per_length]),
        (em.beam.stiffness, [r["k2"]], [B.length, B.EA, B.EI]),
        (em.beam.shape_functions, [r["N_u"], r["N_w"]], [B.xi, B.length]),
        (em.motor.mass, [r["m1"]], [M.l11, M.l12, M.l13, M.m1, M.J1, M.m10, M.J10]),
        (em.motor.stiffness, [r["k1"]], [M.l11, M.l12, M.l13, M.EI1, M.GJ1]),
        (em.motor.magnetic_stiffness, [r["k01"]], timed),
        (em.motor.magnetic_stiffness_parts, [r["K11"], r["K12"], r["K13"]], mag),
        (em.motor.torque, [r["Te"]], state),
        (em.motor.torque_coefficients, [r["g1"], r["Q0"], r["Qc"], r["Qs"]], mag),
        (em.motor.magnetic_force, [r["f_mag"]], state),
    ]


def test_casadi_values_match_sympy_at_random_inputs(em):
    rng = np.random.default_rng(11)
    for fn, exprs, symbols in _exports(em):
        lam = [sp.lambdify(symbols, e, "numpy") for e in exprs]
        for _ in range(3):
            x = rng.uniform(0.2, 2.0, len(symbols))
            got = fn(*x)
            got = got if isinstance(got, tuple) else (got,)
            for g, f, e in zip(got, lam, exprs):
                ref = np.atleast_2d(np.array(f(*x), dtype=float))
                g = np.array(g)
                scale = np.abs(ref).max()
                np.testing.assert_allclose(g, ref.reshape(g.shape), rtol=1e-12, atol=1e-12 * scale,
                                           err_msg=fn.name())
        # one point also through evalf (arbitrary precision)
        x = rng.uniform(0.2, 2.0, len(symbols))
        got = fn(*x)
        got = got if isinstance(got, tuple) else (got,)
        subs = dict(zip(symbols, x))
        first = exprs[0] if isinstance(exprs[0], sp.MatrixBase) else sp.Matrix([[exprs[0]]])
        ref = np.array(first.evalf(30, subs=subs), dtype=float)
        np.testing.assert_allclose(np.array(got[0]), ref.reshape(np.array(got[0]).shape), rtol=1e-12,
                                   atol=1e-12 * np.abs(ref).max())


def test_function_names_and_signatures_are_the_contract(em):
    expected = {
        "beam_mass": (["length", "mass_per_length"], ["M"]),
        "beam_stiffness": (["length", "EA", "EI"], ["K"]),
        "beam_shape": (["xi", "length"], ["N_u", "N_w"]),
        "motor_mass": (["l11", "l12", "l13", "m1", "J1", "m10", "J10"], ["M"]),
        "motor_stiffness": (["l11", "l12", "l13", "EI1", "GJ1"], ["K"]),
        "motor_magnetic_stiffness": (["t", "R1", "L01", "Lambda0", "sigma", "F1m", "F2m", "phi", "omega0", "s"],
                                     ["K01"]),
        "motor_magnetic_parts": (["R1", "L01", "Lambda0", "sigma", "F1m", "F2m", "phi"], ["K11", "K12", "K13"]),
        "motor_torque": (["t", "u1", "u2", "R1", "L01", "Lambda0", "sigma", "F1m", "F2m", "phi", "omega0", "s"],
                         ["Te"]),
        "motor_torque_coefficients": (["R1", "L01", "Lambda0", "sigma", "F1m", "F2m", "phi"],
                                      ["g1", "Q0", "Qc", "Qs"]),
        "motor_magnetic_force": (["t", "u1", "u2", "R1", "L01", "Lambda0", "sigma", "F1m", "F2m", "phi", "omega0",
                                  "s"], ["f"]),
    }
    fns = em.functions()
    assert set(fns) == set(expected)
    for name, (ins, outs) in expected.items():
        assert fns[name].name_in() == ins and fns[name].name_out() == outs, name
    assert em.order == 2 and em.mmf_pole_pairs == 1
    assert "motor_torque(t, u1, u2" in str(em)
    frame = em.to_frame()
    assert list(frame["function"]) == list(fns)


def test_sympy_to_casadi_vector_inputs_and_errors():
    a, b, c = sp.symbols("a b c", real=True)
    f = sympy_to_casadi("f", [sp.Matrix([[a * b, sp.sqrt(c)], [sp.cos(a) ** 3, 1 / b]])], [[a, b], c],
                        ["ab", "c"], ["F"])
    np.testing.assert_allclose(np.array(f([0.3, 2.0], 4.0)),
                               [[0.6, 2.0], [np.cos(0.3) ** 3, 0.5]], rtol=1e-15)
    with pytest.raises(DerivationError, match="not among the Function inputs"):
        sympy_to_casadi("g", [a * c], [a], ["a"], ["y"])
    with pytest.raises(DerivationError, match="complex"):
        sympy_to_casadi("g", [sp.I * a], [a], ["a"], ["y"])
    with pytest.raises(DerivationError, match="input names"):
        sympy_to_casadi("g", [a], [a], ["a", "b"], ["y"])
    with pytest.raises(DerivationError, match="unevaluated"):
        sympy_to_casadi("g", [sp.Integral(a * b, (b, 0, 1))], [a], ["a"], ["y"])


def test_cache_directory_precedence(monkeypatch, tmp_path):
    monkeypatch.delenv("MOTORLINK_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert mcache.cache_directory() == tmp_path / "xdg" / "motorlink"
    monkeypatch.setenv("MOTORLINK_CACHE_DIR", str(tmp_path / "explicit"))
    assert mcache.cache_directory() == tmp_path / "explicit"
    monkeypatch.delenv("MOTORLINK_CACHE_DIR")
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert mcache.cache_directory() == tmp_path / "home" / ".cache" / "motorlink"


def test_cache_key_depends_on_inputs_versions_and_sources(monkeypatch):
    k = mcache.cache_key({"eccentricity_order": 2, "mmf_pole_pairs": 1})
    assert k == mcache.cache_key({"mmf_pole_pairs": 1, "eccentricity_order": 2})
    assert k != mcache.cache_key({"eccentricity_order": 3, "mmf_pole_pairs": 1})
    assert k != mcache.cache_key({"eccentricity_order": 2, "mmf_pole_pairs": 2})
    monkeypatch.setattr(mcache, "source_hash", lambda: "edited")
    assert k != mcache.cache_key({"eccentricity_order": 2, "mmf_pole_pairs": 1})
    monkeypatch.setattr(sp, "__version__", "0.0-test")
    assert k != mcache.cache_key({"eccentricity_order": 2, "mmf_pole_pairs": 1})


def test_cache_roundtrip_and_corrupt_entry_is_rebuilt(em, monkeypatch, tmp_path):
    # the cache logic is under test, not SymPy: the "derivation" made in the private folder below is
    # the session's paper models (the em fixture: derived once per session, tests/conftest.py) exported
    # to CasADi again, made once; the rebuild gets it again. Before, this test derived the order-0
    # models of its own (8 s of SymPy on two slow cores) that no other test uses.
    made = []

    def derive_once(order: int, pole_pairs: int):
        assert (order, pole_pairs) == (em.order, em.mmf_pole_pairs)
        if not made:
            results = {name: em.sympy[name] for name in em.sympy}
            made.append((results, symbolic_models._export(results)))
        return made[0]

    monkeypatch.setenv("MOTORLINK_CACHE_DIR", str(tmp_path))
    clear_memory_cache()
    monkeypatch.setattr(symbolic_models, "derive_element_models", derive_once)
    cold = element_models()
    assert cold.source == "derived"
    files = list(tmp_path.iterdir())
    assert len(files) == 1 and files[0].suffix == ".json"  # atomic write: no temporary file left
    clear_memory_cache()
    warm = element_models()
    assert warm.source == "cache"
    x = (0.3, 1.2e6, 2.5)
    np.testing.assert_array_equal(np.array(warm.beam.stiffness(*x)), np.array(cold.beam.stiffness(*x)))
    assert sp.simplify(warm.sympy["k2"] - cold.sympy["k2"]) == sp.zeros(8, 8)
    # garbage in the entry: warned, rebuilt, never trusted
    files[0].write_text("{ this is not json")
    clear_memory_cache()
    with pytest.warns(RuntimeWarning, match="unreadable"):
        rebuilt = element_models()
    assert rebuilt.source == "derived" and len(made) == 1
    json.loads(files[0].read_text())  # the entry was rewritten and is valid again
    np.testing.assert_array_equal(np.array(rebuilt.beam.stiffness(*x)), np.array(cold.beam.stiffness(*x)))
    # a tampered payload (valid JSON, wrong checksum) is also refused (load_entry is what element_models
    # reads first; a refusal there is what triggered the rebuild above, so no third derivation is needed)
    doc = json.loads(files[0].read_text())
    key = doc["key"]
    assert mcache.load_entry(key) is not None
    doc["payload"]["casadi"]["beam_stiffness"] = doc["payload"]["casadi"]["beam_mass"]
    files[0].write_text(json.dumps(doc))
    with pytest.warns(RuntimeWarning, match="checksum"):
        assert mcache.load_entry(key) is None
    clear_memory_cache()
    assert not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]


def test_latex_of_every_quantity(em):
    tex = em.latex()
    for name in ("T1", "N11", "N12", "T2", "N2", "m1", "k1", "k01", "m2", "k2", "K11", "K12", "K13", "Te"):
        assert name in tex and len(tex[name]) > 10, name
    assert r"\int" in tex["N12"] and r"\alpha" in tex["N12"]
    entries = matrix_entries_latex(em.sympy["k2"])
    # k2: upper triangle of the symmetric 8x8, axial block 3 nonzero + bending 6x6 block 21 nonzero
    assert len(entries) == 3 + 21
    assert (1, 1, r"\frac{EA}{l_{2}}") in entries
    with pytest.raises(DerivationError):
        matrix_entries_latex("not a matrix")


def test_numpy_evaluator_single_batched_and_jit(em):
    from motorlink.symbolic.to_casadi import NumpyEvaluator

    rng = np.random.default_rng(5)
    f = em.motor.magnetic_stiffness
    single = NumpyEvaluator(f)
    x = rng.uniform(0.2, 2.0, f.n_in())
    np.testing.assert_array_equal(single(*x)[0], f(*x).full())
    n = 7
    data = rng.uniform(0.2, 2.0, (f.n_in(), n))
    batched = NumpyEvaluator(f, batch=n)(*data)[0]
    assert batched.shape == (n, 4, 4)
    for k in range(n):
        np.testing.assert_allclose(batched[k], f(*data[:, k]).full(), rtol=1e-14, atol=0)
    with pytest.raises(DerivationError, match="takes 10 inputs"):
        single(1.0)
    with pytest.raises(DerivationError, match="batch"):
        NumpyEvaluator(f, batch=0)
    try:
        jitted = NumpyEvaluator(em.beam.shape_functions, batch=3, jit=True)
    except DerivationError as exc:  # no C compiler on this machine: the error must say so
        assert "C compiler" in str(exc)
    else:
        Nu, Nw = jitted(np.array([0.0, 0.5, 1.0]), np.array([0.3, 0.3, 0.3]))
        np.testing.assert_allclose(Nw[1], em.beam.shape_functions(0.5, 0.3)[1].full(), rtol=1e-14)
        np.testing.assert_allclose(Nu[2], [[0, 0, 0, 0, 1, 0, 0, 0]], atol=1e-15)
