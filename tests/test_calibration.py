"""Calibration to natural frequencies (motorlink.model.calibration).

References: synthetic measurements — frequencies of a design with KNOWN parameters
(built independently through the Design fields: scaled constituent moduli, V_f, pin
mass, crank-root spring, bending side) — which the fit must recover; central finite
differences for the exact eigenvalue-sensitivity Jacobian.
"""
from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from motorlink.design import load_design, paper_design
from motorlink.errors import DesignError
from motorlink.materials import effective_material
from motorlink.cli.commands.calibrate import calibrate_command
from motorlink.model import MotorLinkageSystem, calibrate
from motorlink.model.calibration import _Problem, scale_moduli


@pytest.fixture(scope="module")
def design():
    return paper_design("1-links")


def _links(design, **link_changes):
    lk = design.linkage
    return {n: replace(getattr(lk, n), **{k: (v(getattr(lk, n)) if callable(v) else v) for k, v in link_changes.items()})
            for n in ("crank", "coupler", "rocker")}


def test_scale_moduli_scales_effective_modulus(design):
    m = design.linkage.crank.material
    assert effective_material(scale_moduli(m, 1.37)).axial_modulus == pytest.approx(
        1.37 * effective_material(m).axial_modulus, rel=1e-12)


def test_recovers_modulus_factor_and_pin_mass(design):
    lk = design.linkage
    truth = design.with_(linkage=replace(lk, pin_mass=0.04, **_links(design, material=lambda l: scale_moduli(l.material, 1.3))))
    f = MotorLinkageSystem(truth).natural_frequencies(0.0, 4)
    r = calibrate(design, f, ["modulus_factor", "pin_mass"])
    assert r.success and r.identifiable
    assert r.values["modulus_factor"] == pytest.approx(1.3, rel=1e-6)
    assert r.values["pin_mass"] == pytest.approx(0.04, rel=1e-6)
    np.testing.assert_allclose(MotorLinkageSystem(r.design).natural_frequencies(0.0, 4), f, rtol=1e-8)
    assert "modulus_factor" in r.summary() and len(r.to_frame()) == 4


def test_recovers_fibre_volume_fraction(design):
    truth = design.with_(linkage=replace(design.linkage, **_links(
        design, material=lambda l: replace(l.material, fibre_volume_fraction=0.55))))
    f = MotorLinkageSystem(truth).natural_frequencies(0.7, 3)
    r = calibrate(design, f, ["fibre_volume_fraction"], angle=0.7)
    assert r.values["fibre_volume_fraction"] == pytest.approx(0.55, rel=1e-6)


def test_recovers_crank_root_stiffness(design):
    truth = design.with_(linkage=replace(design.linkage, crank_root="spring", crank_root_stiffness=800.0))
    f = MotorLinkageSystem(truth).natural_frequencies(0.0, 3)
    r = calibrate(design, f, ["crank_root_stiffness"])
    assert r.values["crank_root_stiffness"] == pytest.approx(800.0, rel=1e-5)
    assert r.design.linkage.crank_root == "spring"


def test_picks_bending_side(design):
    truth = design.with_(linkage=replace(design.linkage, **_links(design, bending_side="width")))
    f = MotorLinkageSystem(truth).natural_frequencies(0.0, 3)
    r = calibrate(design, f, ["bending_side", "modulus_factor"])
    assert r.values["bending_side"] == "width"
    assert r.values["modulus_factor"] == pytest.approx(1.0, rel=1e-6)
    assert r.side_costs["width"] < 1e-16 < r.side_costs["thickness"]


def test_jacobian_matches_finite_differences(design):
    prob = _Problem(design, ("modulus_factor", "pin_mass", "fibre_volume_fraction"), "thickness", (1, 2, 3, 4),
                    0.3, None, None)
    x = np.array([1.1, 0.02, 0.55])
    _, J = prob.frequencies(x, jac=True)
    for j in range(x.size):
        h = 1e-5 * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        fd = (prob.frequencies(xp)[0] - prob.frequencies(xm)[0]) / (2 * h)
        np.testing.assert_allclose(J[:, j], fd, rtol=1e-4)


def test_unidentifiable_pair_is_reported(design):
    """E_x scale and V_f both act mainly through E: strongly correlated, ill-conditioned."""
    f = MotorLinkageSystem(design).natural_frequencies(0.0, 3) * 1.05
    r = calibrate(design, f, ["modulus_factor", "fibre_volume_fraction"])
    assert abs(r.correlation[0, 1]) > 0.99
    assert r.condition > 100 and not r.identifiable


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"target_hz": [30.0], "free": ["youngs"]}, "free"),
        ({"target_hz": [30.0], "free": ["modulus_factor", "pin_mass"]}, "not determined"),
        ({"target_hz": "30,-4", "free": ["modulus_factor"]}, "target_hz"),
        ({"target_hz": [30.0, 40.0], "free": ["modulus_factor"], "modes": [1]}, "modes"),
    ],
)
def test_bad_input(design, kwargs, words):
    with pytest.raises(DesignError, match=words):
        calibrate(design, **kwargs)


def test_calibrate_command_writes_design(design, tmp_path):
    f = MotorLinkageSystem(design).natural_frequencies(0.0, 3) * 1.1
    out = tmp_path / "cal.toml"
    res = json.loads(calibrate_command("paper-1links", ",".join(f"{x:.10g}" for x in f), "modulus_factor",
                                       out=out, as_json=True))
    # f ∝ √E for the links alone; the (stiff, constant) motor shaft makes it slightly more
    assert res["values"]["modulus_factor"] == pytest.approx(1.21, rel=3e-3)
    np.testing.assert_allclose(res["fitted_hz"], f, rtol=2e-3)
    again = MotorLinkageSystem(load_design(out)).natural_frequencies(0.0, 3)
    np.testing.assert_allclose(again, res["fitted_hz"], rtol=1e-8)


def test_a_target_out_of_reach_is_not_called_converged(design):
    """The paper's 47/153/269 Hz with only the fibre volume fraction free: the fit ends on the
    upper bound of V_f with large residuals; that is reported as unreachable, naming the bound
    (issue 14), not as converged."""
    from motorlink.model.calibration import calibrate

    res = calibrate(design, [47.0, 153.0, 269.0], ["fibre_volume_fraction"])
    assert not res.success
    assert "unreachable" in res.message and "fibre_volume_fraction at its upper bound" in res.message
    assert np.abs(res.residuals).max() > 0.1
