"""``motorlink mms FILE --verify`` (issue 10): multiple-scales numbers beside the numeric engine's.

The numeric numbers are themselves checked against independent references here (DLMF §28.6 for
the Mathieu transition curves, the Lindstedt-Poincare series for the Duffing backbone), so the
report's differences are the multiple-scales errors, of the size the expansion order predicts.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from motorlink.analysis.verify import FLAG_FACTOR, verify_file

EX = Path(__file__).resolve().parents[1] / "examples" / "oscillators"


def test_mathieu_boundaries_against_dlmf():
    """u'' + (delta + 2 eps cos 2t) u = 0 (eps = 0.1): DLMF 28.6.1-2 with q = -eps give
    delta = 1 -+ eps - eps^2/8 +- eps^3/64 - eps^4/1536; the numeric (Floquet) boundary agrees
    to 1e-7, and the first-order MMS one (1 -+ eps) differs by -eps^2/8 = -1.25e-3, i.e.
    -0.0125 in detuning units (about eps/8, well inside 3 eps)."""
    rep = verify_file(EX / "mathieu.toml")
    rows = sorted((r for r in rep.rows if r.what == "stability_boundaries"), key=lambda r: r.mms)
    assert len(rows) == 2 and not rep.flagged and rep.order == 1
    e = 0.1
    dlmf = [1 - e - e**2 / 8 + e**3 / 64 - e**4 / 1536, 1 + e - e**2 / 8 - e**3 / 64 - e**4 / 1536]
    for r, ref, m in zip(rows, dlmf, (1 - e, 1 + e)):
        assert r.numeric == pytest.approx(ref, abs=1e-7)
        assert r.mms == pytest.approx(m, abs=1e-12)
        assert r.difference == pytest.approx((ref - m) / e, abs=1e-5) and r.unit == "detuning"
        assert r.allowed == pytest.approx(FLAG_FACTOR * e)


def test_duffing_backbone_error_is_the_lindstedt_term():
    """Nayfeh 1981 §4.1 (Lindstedt-Poincare): omega = 1 + 3/8 eps A^2 - 21/256 eps^2 A^4, so in the
    first-harmonic amplitude a the first-order MMS omega(a) is off by -15/256 eps^2 a^4 (eps = 0.05,
    a = 1: -1.465e-4, or -2.93e-3 in detuning units); within 10 %."""
    rep = verify_file(EX / "duffing_backbone.toml")
    top = max(rep.rows, key=lambda r: r.mms)
    assert "a = 1" in top.quantity and not rep.flagged
    assert top.difference == pytest.approx(-15 / 256 * 0.05**2 / 0.05, rel=0.1)


def test_superharmonic_peak_is_flagged_and_not_expressible_kinds_are_listed():
    """Duffing super-harmonic (3 Omega ~ w0, eps = 0.02): the first-order peak amplitude is 19 % above
    the numeric one (harmonic 3 of the response), more than 3 eps = 6 %: flagged. A
    first_order_solution request is listed as not verified, with the reason."""
    rep = verify_file(EX / "duffing_superharmonic.toml")
    peak = next(r for r in rep.rows if r.quantity == "peak amplitude")
    assert peak.flagged and peak.difference < -0.1
    m = verify_file(EX / "quadratic_cubic_backbone.toml")
    assert any(w == "first_order_solution" and "not a number" in why for _, w, why in m.skipped)


@pytest.mark.slow
def test_saturation_steady_states_on_the_period_2_orbit():
    """1:2 internal resonance (N&M Sec. 6.5, eps = 0.05): Newton on the period-2 orbit from the
    multiple-scales fixed point. At sigma2 = 0 (exact tuning) the saturated a2 = 4 sqrt(mu1^2) = 0.2
    (N&M) and the numeric harmonic Omega of u2 agrees to 0.2 %; u1 (harmonic Omega/2) to 1e-4."""
    rep = verify_file(EX / "internal_resonance_saturation.toml")
    assert len(rep.rows) == 6 and not rep.flagged
    at0 = [r for r in rep.rows if r.quantity.endswith("Omega = 2")]
    u2 = next(r for r in at0 if "u2" in r.quantity)
    assert u2.mms == pytest.approx(0.2, rel=1e-9) and u2.numeric == pytest.approx(0.2, rel=5e-3)


def test_cli_verify_json(tmp_path, capsys):
    from motorlink.cli import main

    text = (EX / "mathieu.toml").read_text()
    (tmp_path / "m.toml").write_text(text[: text.index("[[evaluate]]\n# u1")])  # without first_order_solution
    # main() in this process: what `python -m motorlink.cli mms FILE --verify --json` runs (tests/test_cli.py
    # checks that process's start-up, exit status and stderr), without a fresh interpreter's 3 s start-up
    rc = main(["mms", str(tmp_path / "m.toml"), "--verify", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    data = json.loads(out)
    assert data["verify"]["flagged"] == 0 and len(data["verify"]["rows"]) == 5
    growth = [r for r in data["verify"]["rows"] if r["what"] == "eigenvalues"]
    # Mathieu growth rate eps/2 sqrt(1 - delta1^2) (N&M Sec. 5.2) against the Floquet exponent ln|mu|/T
    assert growth[0]["mms"] == pytest.approx(0.05, rel=1e-12) and abs(growth[0]["numeric"] - 0.05) < 1e-3
    assert data["evaluate"][0]["data"]["values"][0]["detuning"] == "delta1"


@pytest.mark.slow
def test_subharmonic_response_is_verified_on_the_period_3_orbit():
    """Omega ~ 3 w0 (N&M Sec. 4.1.3, eps = 0.05): Newton on the period-3 orbit from the numeric
    period-1 orbit plus the multiple-scales free oscillation. Away from the minimum amplitude the
    first-order amplitude is within 1.5 % of the numeric harmonic Omega/3 (the shooting check of
    tests/test_mms_textbook.py measured 1.4 % at sigma = 2)."""
    rep = verify_file(EX / "duffing_subharmonic.toml")
    rows = [r for r in rep.rows if "sub-harmonic amplitude" in r.quantity]
    assert len(rows) == 4 and not rep.flagged
    assert all(abs(r.difference) < 0.02 for r in rows[1:])
