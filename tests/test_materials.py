"""Tests of motorlink.materials (paper Section 2.2, Eq. 9-14; Section 4 (3)-(4)).

Every check compares with a reference that does not come from motorlink's own output:
closed forms (Jones, *Mechanics of Composite Materials*, 2nd ed.), hand arithmetic of the
micromechanics formulas (Chamis 1983; Jones Sec. 3.2, 3.5), an independent 4th-order
tensor rotation (numpy.einsum), and the isotropic Lamé stiffness.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from motorlink.design.specs import (
    BraidedComposite,
    Design,
    Fibre,
    Linkage,
    LinkSpec,
    Matrix,
    MotorSpec,
)
from motorlink.errors import DesignError
from motorlink.materials import (
    MICROMECHANICS,
    LaminaProperties,
    compliance_matrix,
    effective_material,
    halpin_tsai_modulus,
    isotropic_stiffness,
    lamina_properties,
    material_report,
    reuss_mean,
    rotate_stiffness,
    stiffness_closed_form,
    stiffness_matrix,
    strain_bond_matrix,
    stress_bond_matrix,
    voigt_mean,
    yarn_directions,
    yarn_frame,
)

RULES = tuple(MICROMECHANICS)
DEG = math.pi / 180.0
ONE_LINKS = dict(braid_angle=30 * DEG, braid_angle_beta=30 * DEG)  # Section 4 (3)
TWO_LINKS = dict(braid_angle=53 * DEG, braid_angle_beta=47 * DEG)  # Section 4 (4)
SINGLE = (1.0, 0.0, 0.0, 0.0)
VOIGT = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))


def _tensor(c6: np.ndarray) -> np.ndarray:
    """4th-order stiffness C_ijkl from the 6×6 (engineering-strain Voigt) matrix."""
    c = np.empty((3, 3, 3, 3))
    for a, (i, j) in enumerate(VOIGT):
        for b, (k, l) in enumerate(VOIGT):
            for p, q in {(i, j), (j, i)}:
                for r, s in {(k, l), (l, k)}:
                    c[p, q, r, s] = c6[a, b]
    return c


def _voigt(c4: np.ndarray) -> np.ndarray:
    return np.array([[c4[i, j, k, l] for (k, l) in VOIGT] for (i, j) in VOIGT])


def _lamina(rule: str = "chamis") -> LaminaProperties:
    return lamina_properties(Fibre(), Matrix(), 0.6, rule)


# --- Eq. (10): lamina stiffness ------------------------------------------------------------


@pytest.mark.parametrize("rule", RULES)
def test_stiffness_is_inverse_of_compliance_and_matches_corrected_eq10(rule):
    lam = _lamina(rule)
    s, c = compliance_matrix(lam), stiffness_matrix(lam)
    assert_allclose(c @ s, np.eye(6), atol=1e-12)
    scale = np.abs(c).max()
    # Corrected closed form of Eq. (10) (NOTES.md item 1) against inv(S), 1e-12 relative.
    assert_allclose(stiffness_closed_form(lam), np.linalg.inv(s), rtol=1e-12, atol=1e-12 * scale)
    assert c[3, 3] == pytest.approx(lam.G23, rel=1e-12)
    assert c[4, 4] == pytest.approx(lam.G12, rel=1e-12)
    assert c[5, 5] == pytest.approx(lam.G12, rel=1e-12)


def test_compliance_entries_follow_jones_eq_2_17():
    lam = _lamina()
    s = compliance_matrix(lam)
    assert s[0, 0] == 1 / lam.E11 and s[1, 1] == s[2, 2] == 1 / lam.E22
    assert s[0, 1] == s[1, 0] == -lam.nu12 / lam.E11
    assert s[1, 2] == -lam.nu23 / lam.E22
    assert lam.nu21 / lam.E22 == pytest.approx(lam.nu12 / lam.E11, rel=1e-15)  # reciprocity


# --- micromechanics ------------------------------------------------------------------------

# Hand arithmetic, T300/epoxy at V_f = 0.6 (E_m = 2·1.26·1.35 = 3.402 GPa, √0.6 = 0.774597):
#   E11 = 0.6·230 + 0.4·3.402 = 139.3608 GPa, ν12 = 0.6·0.25 + 0.4·0.35 = 0.29 (all rules)
#   Chamis (1983): E22 = 3.402/(1 − 0.774597·(1 − 3.402/15)) = 8.482059 GPa,
#       G12 = 1.26/(1 − 0.774597·(1 − 1.26/15)) = 4.337806, G23 = 1.26/(1 − 0.774597·(1 − 1.26/7)) = 3.453656
#   Reuss (Jones Eq. 3.13): E22 = 1/(0.6/15 + 0.4/3.402) = 6.346068, G12 = 2.797513, G23 = 2.480315
#   Halpin–Tsai (Jones Eq. 3.63): G12: η = (11.90476 − 1)/(11.90476 + 1) = 0.845018,
#       G12 = 1.26·(1 + 0.507011)/(1 − 0.507011) = 3.851677; E22 (ξ = 2) = 8.186140; G23 = 3.062093
HAND = {
    "chamis": (8.482059097624902, 4.337805561898169, 3.453656427954106),
    "rule_of_mixtures": (6.346067751081929, 2.797513321492007, 2.4803149606299213),
    "halpin_tsai": (8.186139843181635, 3.851676646706587, 3.062093023255815),
}


@pytest.mark.parametrize("rule", RULES)
def test_micromechanics_against_hand_values(rule):
    lam = _lamina(rule)
    assert lam.rule == rule
    assert lam.E11 == pytest.approx(139.3608e9, rel=1e-12)
    assert lam.nu12 == pytest.approx(0.29, rel=1e-12)
    e22, g12, g23 = HAND[rule]
    assert lam.E22 == pytest.approx(e22 * 1e9, rel=1e-9)
    assert lam.G12 == pytest.approx(g12 * 1e9, rel=1e-9)
    assert lam.G23 == pytest.approx(g23 * 1e9, rel=1e-9)
    assert lam.nu23 == pytest.approx(e22 / (2 * g23) - 1, rel=1e-9)
    assert lam.density == pytest.approx(0.6 * 1760 + 0.4 * 1360, rel=1e-12)  # Eq. (8), NOTES item 8


@pytest.mark.parametrize("rule", RULES)
def test_micromechanics_limits_give_matrix_and_fibre(rule):
    f, m = Fibre(), Matrix()
    lam0 = lamina_properties(f, m, 0.0, rule)
    assert_allclose(
        [lam0.E11, lam0.E22, lam0.G12, lam0.G23, lam0.nu12, lam0.nu23, lam0.density],
        [m.youngs_modulus, m.youngs_modulus, m.shear_modulus, m.shear_modulus, m.poisson, m.poisson, m.density],
        rtol=1e-12,
    )
    lam1 = lamina_properties(f, m, 1.0, rule)
    assert_allclose(
        [lam1.E11, lam1.E22, lam1.G12, lam1.G23, lam1.nu12, lam1.nu23, lam1.density],
        [f.longitudinal_modulus, f.transverse_modulus, f.shear_modulus_12, f.shear_modulus_23,
         f.poisson_12, f.poisson_23, f.density],
        rtol=1e-12,
    )


def test_halpin_tsai_limits_are_reuss_and_voigt():
    # Jones Sec. 3.5: ξ = 0 gives the series (Reuss) and ξ → ∞ the parallel (Voigt) model.
    for vf in (0.1, 0.45, 0.8):
        assert halpin_tsai_modulus(15e9, 3.4e9, vf, 0.0) == pytest.approx(reuss_mean(15e9, 3.4e9, vf), rel=1e-12)
        assert halpin_tsai_modulus(15e9, 3.4e9, vf, 1e12) == pytest.approx(voigt_mean(15e9, 3.4e9, vf), rel=1e-9)


# --- rotation ------------------------------------------------------------------------------


def test_yarn_directions_and_frames():
    a, b = 0.5, 0.8
    d = yarn_directions(a, b)
    assert_allclose(np.linalg.norm(d, axis=1), 1.0, rtol=1e-14)
    assert_allclose(d[:, 0], math.cos(a), rtol=1e-14)  # angle α with x
    expected_signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]])
    assert (np.sign(d[:, 1:]) == expected_signs).all()
    assert_allclose(np.abs(np.arctan2(d[:, 2], d[:, 1])), [b, math.pi - b, math.pi - b, b], rtol=1e-13)
    for j in range(4):
        r = yarn_frame(a, b, j, transverse_angle=0.3 * j)
        assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-14)
        assert_allclose(r[0], d[j], atol=1e-15)


def test_bond_matrix_equals_tensor_rotation():
    # Independent reference: rotate the 4th-order tensor with einsum, C'_ijkl -> a_pi a_qj a_rk a_sl.
    c_local = stiffness_matrix(_lamina())
    a = yarn_frame(0.7, 0.4, 1, transverse_angle=0.25)
    c_beam = rotate_stiffness(c_local, a)
    ref = np.einsum("pi,qj,rk,sl,pqrs->ijkl", a, a, a, a, _tensor(c_local))
    assert_allclose(c_beam, _voigt(ref), rtol=1e-12, atol=1e-12 * np.abs(c_local).max())
    assert_allclose(stress_bond_matrix(a), np.linalg.inv(strain_bond_matrix(a)).T, atol=1e-13)


def test_rotation_does_not_depend_on_transverse_axes():
    c_local = stiffness_matrix(_lamina())
    ref = rotate_stiffness(c_local, yarn_frame(0.6, 0.9, 2))
    for psi in (0.3, 1.1, 2.5):
        assert_allclose(rotate_stiffness(c_local, yarn_frame(0.6, 0.9, 2, psi)), ref,
                        rtol=1e-12, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("alpha, beta", [(30 * DEG, 30 * DEG), (53 * DEG, 47 * DEG), (80 * DEG, 5 * DEG)])
def test_single_yarn_invariants_and_jones_off_axis_modulus(alpha, beta):
    comp = BraidedComposite(braid_angle=alpha, braid_angle_beta=beta, yarn_fractions=SINGLE)
    em = effective_material(comp)
    c0 = _tensor(stiffness_matrix(em.lamina))
    c1 = _tensor(np.asarray(em.stiffness))
    for spec in ("iijj->", "ijij->"):  # two invariants of the 4th-order tensor
        assert np.einsum(spec, c1) == pytest.approx(np.einsum(spec, c0), rel=1e-12)
    lam = em.lamina
    c, s = math.cos(alpha), math.sin(alpha)
    inv_ex = c**4 / lam.E11 + (1 / lam.G12 - 2 * lam.nu12 / lam.E11) * s**2 * c**2 + s**4 / lam.E22  # Jones Eq. 2.98
    assert em.compliance[0, 0] == pytest.approx(inv_ex, rel=1e-12)
    assert em.axial_modulus == pytest.approx(1 / inv_ex, rel=1e-12)


# --- averaging -----------------------------------------------------------------------------


@pytest.mark.parametrize("rule", RULES)
def test_alpha_zero_gives_the_ud_lamina(rule):
    comp = BraidedComposite(braid_angle=0.0, micromechanics=rule)
    em = effective_material(comp)
    assert em.axial_modulus == pytest.approx(em.lamina.E11, rel=1e-12)
    assert em.shear_modulus == pytest.approx(em.lamina.G12, rel=1e-12)
    stiff = effective_material(BraidedComposite(braid_angle=0.0, micromechanics=rule, axial_modulus_rule="stiffness"))
    assert stiff.axial_modulus == pytest.approx(stiffness_closed_form(stiff.lamina)[0, 0], rel=1e-12)


@pytest.mark.parametrize("rule", RULES)
def test_isotropic_constituents_give_isotropic_material(rule):
    e, nu = 70e9, 0.3
    g = e / (2 * (1 + nu))
    fibre = Fibre(e, e, g, g, nu, 2700.0, name="iso")
    matrix = Matrix(g, nu, 2000.0, name="iso")
    ref = isotropic_stiffness(e, nu)  # Lamé form, independent of the lamina code
    lam = lamina_properties(fibre, matrix, 0.6, rule)
    assert_allclose(stiffness_matrix(lam), ref, rtol=1e-12, atol=1e-12 * e)
    for alpha, beta in ((0.0, 0.0), (0.4, 1.2), (53 * DEG, 47 * DEG), (math.pi / 2, 0.3)):
        em = effective_material(BraidedComposite(fibre, matrix, 0.6, alpha, beta, rule))
        assert_allclose(em.stiffness, ref, rtol=1e-11, atol=1e-11 * e)
        assert em.axial_modulus == pytest.approx(e, rel=1e-11)
        assert em.shear_modulus == pytest.approx(g, rel=1e-11)


_mod = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False)  # noqa: E731


@settings(max_examples=30, deadline=None)
@given(
    ef1=_mod(50e9, 500e9), ef2=_mod(5e9, 50e9), gf12=_mod(3e9, 50e9), nuf23=_mod(0.0, 0.6),
    nuf12=_mod(0.1, 0.4), gm=_mod(0.5e9, 5e9), num=_mod(0.2, 0.45), vf=_mod(0.05, 0.95),
    alpha=_mod(0.0, math.pi / 2), beta=_mod(0.0, math.pi / 2), rule=st.sampled_from(RULES),
    yf=st.lists(_mod(0.0, 1.0), min_size=4, max_size=4).filter(lambda v: sum(v) > 0.1),
)
def test_lamina_and_average_are_symmetric_positive_definite(ef1, ef2, gf12, nuf23, nuf12, gm, num, vf, alpha, beta, rule, yf):
    fibre = Fibre(ef1, ef2, gf12, ef2 / (2 * (1 + nuf23)), nuf12, 1800.0)
    matrix = Matrix(gm, num, 1200.0)
    yf = tuple(v / sum(yf) for v in yf)
    yf = yf[:3] + (max(1.0 - sum(yf[:3]), 0.0),)
    em = effective_material(BraidedComposite(fibre, matrix, vf, alpha, beta, rule, "compliance", yf))
    for c in (stiffness_matrix(em.lamina), np.asarray(em.stiffness)):
        assert_allclose(c, c.T, rtol=0, atol=1e-14 * np.abs(c).max())
        assert np.linalg.eigvalsh(c).min() > 0.0
        np.linalg.cholesky(c)


@pytest.mark.parametrize("preset", [ONE_LINKS, TWO_LINKS])
def test_equal_yarn_fractions_give_an_orthotropic_material(preset):
    # The four yarns (+,+), (-,+), (-,-), (+,-) are mirror images in the x-y and x-z planes, so
    # C̄ is orthotropic in the beam axes: no normal-shear and no shear-shear coupling.
    em = effective_material(BraidedComposite(**preset))
    c = np.asarray(em.stiffness)
    tol = 1e-13 * np.abs(c).max()
    assert np.abs(c[:3, 3:]).max() < tol
    assert np.abs(c[3:, 3:] - np.diag(np.diag(c[3:, 3:]))).max() < tol
    lopsided = effective_material(BraidedComposite(yarn_fractions=(0.4, 0.1, 0.4, 0.1), **preset))
    assert np.abs(np.asarray(lopsided.stiffness)[:3, 3:]).max() > 1e3 * tol  # the check can fail


def test_paper_presets_and_2_links_are_axially_softer():
    # NOTES.md item 17: the 2-link braid (α = 53°) makes the links axially much softer.
    for rule in RULES:
        one = effective_material(BraidedComposite(micromechanics=rule, **ONE_LINKS))
        two = effective_material(BraidedComposite(micromechanics=rule, **TWO_LINKS))
        assert two.axial_modulus < 0.5 * one.axial_modulus
        assert one.density == two.density == pytest.approx(1600.0, rel=1e-12)
        for em in (one, two):  # uniaxial strain is stiffer than uniaxial stress: C11 >= 1/S11
            assert em.stiffness[0, 0] > em.axial_modulus
            assert em.lamina.E22 < em.axial_modulus < em.lamina.E11


def test_cache_result_is_shared_and_read_only():
    a = effective_material(BraidedComposite(**ONE_LINKS))
    b = effective_material(BraidedComposite(**ONE_LINKS))
    assert a is b
    with pytest.raises(ValueError):
        a.stiffness[0, 0] = 1.0
    c = effective_material(BraidedComposite(yarn_fractions=[0.25, 0.25, 0.25, 0.25], **ONE_LINKS))
    assert c is a


def test_outputs_dict_frame_summary_plot(tmp_path):
    em = effective_material(BraidedComposite(**TWO_LINKS))
    d = json.loads(json.dumps(em.to_dict()))
    assert {"stiffness_pa", "axial_modulus_pa", "shear_modulus_pa", "density_kg_m3", "lamina",
            "micromechanics", "axial_modulus_rule"} <= set(d)
    assert_allclose(np.array(d["stiffness_pa"]), em.stiffness, rtol=0)
    assert d["axial_modulus_pa"] == em.axial_modulus and d["micromechanics"] == "chamis"
    frame = em.to_frame()
    assert frame.loc["E_x", "value"] == em.axial_modulus
    assert "E_x" in str(em) and "GPa" in em.summary()
    from motorlink.reports.plotting.style import save_figure

    fig, ax = em.plot(n=7)
    assert len(ax.lines) == 3
    assert all(p.exists() for p in save_figure(fig, tmp_path / "material"))


def test_material_report_for_a_design():
    soft = BraidedComposite(**TWO_LINKS)
    design = Design(
        name="two-links",
        motor=MotorSpec(),
        linkage=Linkage(LinkSpec(0.1, material=soft), LinkSpec(0.3, material=soft),
                        LinkSpec(0.25, material=BraidedComposite()), frame_length=0.3),
    )
    rep = json.loads(json.dumps(material_report(design)))
    assert rep["design"] == "two-links" and set(rep["links"]) == {"crank", "coupler", "rocker"}
    assert rep["links"]["crank"]["axial_modulus_pa"] == effective_material(soft).axial_modulus
    assert rep["links"]["rocker"]["axial_modulus_pa"] > rep["links"]["coupler"]["axial_modulus_pa"]


# --- bad input -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "changes, field",
    [
        ({"micromechanics": "mori_tanaka"}, "micromechanics"),
        ({"axial_modulus_rule": "average"}, "axial_modulus_rule"),
        ({"yarn_fractions": (0.5, 0.5, 0.5, 0.5)}, "yarn_fractions"),
        ({"yarn_fractions": (0.5, 0.5, 0.0)}, "yarn_fractions"),
        ({"yarn_fractions": (1.5, -0.5, 0.0, 0.0)}, "yarn_fractions"),
        ({"fibre_volume_fraction": 1.2}, "fibre_volume_fraction"),
        ({"braid_angle": -0.1}, "braid_angle"),
        ({"braid_angle_beta": float("nan")}, "braid_angle_beta"),
        ({"matrix": Matrix(shear_modulus=-1.0)}, "matrix.shear_modulus"),
    ],
)
def test_bad_composite_raises_design_error(changes, field):
    with pytest.raises(DesignError, match=field) as err:
        effective_material(BraidedComposite(**changes))
    assert isinstance(err.value, ValueError)


def test_bad_rule_and_lamina_raise():
    with pytest.raises(DesignError, match="mori_tanaka"):
        lamina_properties(Fibre(), Matrix(), 0.6, "mori_tanaka")
    with pytest.raises(DesignError, match="fibre_volume_fraction"):
        lamina_properties(Fibre(), Matrix(), 1.5)
    with pytest.raises(DesignError, match="nu23"):
        LaminaProperties(100e9, 10e9, 5e9, 2e9, 0.3, 1.5, 1500.0)
    with pytest.raises(DesignError, match="E22"):
        LaminaProperties(100e9, -10e9, 5e9, 2e9, 0.3, 0.3, 1500.0)
    with pytest.raises(DesignError, match="yarn"):
        yarn_frame(0.3, 0.3, 4)
