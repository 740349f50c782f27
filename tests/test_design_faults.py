"""Defaults, typos and bounded work at the API level (issue 12 §1 unit strings, §4, §5).

References are hand calculations written in each test (power factor, synchronous speed,
crank period, the cantilever frequency scale) and the presets' own MMF numbers, which the
preset file documents as computed by ``estimate_mmf`` from the same ratings.
"""
from __future__ import annotations

import math
import time
import tomllib
import warnings
from dataclasses import replace

import numpy as np
import pytest

from motorlink.design import DesignWarning, MotorSpec, design_from_dict, estimate_mmf, load_preset, to_si
from motorlink.design.presets import preset_text
from motorlink.design.plausibility import MAX_EIGENVALUE_SPREAD, _part_scales
from motorlink.errors import DesignError, UnitError
from motorlink import limits


# ------------------------------------------------------------------ unit strings (§1, §4)
@pytest.mark.parametrize("text, said", [
    ("mm", "no number"),
    ("10**10**10 mm", "exponent"),
    ("10 mm**10**10", "exponent"),
    ("1 m**(10)", "exponent"),
    ("1 m^2.5", "exponent"),
    ("1 m^5", "exponent"),
    ("2 " + "*2" * 60 + " mm", "longer than 80"),
    ("__import__('os').system('true') mm", "not allowed"),
    ("1 mm; 2", "not allowed"),
    ("(1) mm", "no number"),
])
def test_unit_strings_are_bounded_before_pint(text, said):
    t0 = time.perf_counter()
    with pytest.raises(UnitError, match=said) as err:
        to_si(text, "length", "links.crank.width")
    assert time.perf_counter() - t0 < 0.5  # "10**10**10" used to hang pint
    assert "links.crank.width" in str(err.value)


@pytest.mark.parametrize("text, dim, si", [
    ("4*pi*1e-7 H/m", "permeability", 4e-7 * math.pi),
    ("1.76 g/cm^3", "density", 1760.0),
    ("2 m^2", "area", 2.0),
    ("5 s^-1", "frequency", 5.0),
    ("1 kg/m**3", "density", 1.0),
    (".5 mm", "length", 5e-4),
    ("-5 mm", "length", -5e-3),
])
def test_ordinary_unit_strings_still_read(text, dim, si):
    assert to_si(text, dim, "f") == pytest.approx(si, rel=1e-15)


# ------------------------------------------------------------------ MMF defaults (§4)
def test_motor_without_mmf_gets_the_estimate_from_its_ratings():
    m = MotorSpec()
    assert (m.stator_mmf, m.rotor_mmf, m.current_phase) == tuple(estimate_mmf(replace(m)))
    # the paper preset wrote the same estimate explicitly (preset file, [motor] comment)
    assert load_preset("paper-1links").motor == m
    assert round(m.stator_mmf) == 997 and round(m.rotor_mmf) == 897 and round(math.degrees(m.current_phase)) == 172


def _data(drop=(), **changes):
    data = tomllib.loads(preset_text("paper-1links"))
    for path in drop:
        *head, last = path.split(".")
        t = data
        for k in head:
            t = t[k]
        t.pop(last)
    for path, v in changes.items():
        *head, last = path.split(".")
        t = data
        for k in head:
            t = t.setdefault(k, {})
        t[last] = v
    return data


def test_file_without_mmf_warns_with_the_numbers():
    with pytest.warns(DesignWarning, match=r"estimated from the ratings.*F1m = 997\.3 A, F2m = 896\.9 A"):
        d = design_from_dict(_data(drop=("motor.stator_mmf", "motor.rotor_mmf", "motor.current_phase")))
    assert d.motor == load_preset("paper-1links").motor


def test_file_without_motor_warns():
    with pytest.warns(DesignWarning, match=r"no \[motor\] table"):
        design_from_dict(_data(drop=("motor",)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the linkage alone: nothing to warn about
        design_from_dict(_data(drop=("motor",), **{"options.include_motor": False}))


@pytest.mark.parametrize("drop, named", [
    (("motor.rotor_mmf", "motor.current_phase"), "motor.rotor_mmf: missing while motor.stator_mmf"),
    (("motor.current_phase",), "motor.current_phase: missing while motor.stator_mmf, motor.rotor_mmf are given"),
])
def test_partial_mmf_is_refused(drop, named):
    with pytest.raises(DesignError, match=named):
        design_from_dict(_data(drop=drop))


# ------------------------------------------------------------------ plausibility (§4)
def test_unitless_lengths_are_refused_with_the_unit_meant():
    with pytest.raises(DesignError) as err:
        design_from_dict(_data(**{"links.crank.length": 210, "links.coupler.length": 585,
                                  "links.rocker.length": 430, "linkage.frame_length": 600}))
    text = str(err.value)
    for link, mm in (("crank", 210), ("coupler", 585), ("rocker", 430)):
        assert f'links.{link}.length = {mm} m: implausible link length' in text and f'write "{mm} mm"' in text
    assert "linkage.frame_length = 600 m" in text


def test_power_factor_above_one_is_refused():
    # P/(sqrt3 V I) = 750 / (1.7320508 * 380 * 0.5) = 2.2795 (hand calculation); I > 750/(sqrt3*380) = 1.1395 A
    with pytest.raises(DesignError, match=r"motor.rated_current = 0.5 A with motor.rated_power = 750 W .*power factor .* = 2.279 > 1.*1.14 A"):
        design_from_dict(_data(**{"motor.rated_current": "0.5 A"}))


def test_rated_speed_above_synchronous_is_refused():
    # synchronous speed 60 f / p = 60 * 50 / 2 = 1500 rpm
    with pytest.raises(DesignError, match=r"motor.rated_speed = 1600 rpm: above the synchronous speed .* = 1500 rpm"):
        design_from_dict(_data(**{"motor.rated_speed": "1600 rpm"}))


def test_air_gap_and_crank_speed_refused_and_warned():
    with pytest.raises(DesignError, match=r"motor.air_gap = 40 mm: not smaller than the stator inner radius D1/2 = 37.5 mm"):
        design_from_dict(_data(**{"motor.air_gap": "40 mm"}))
    with pytest.raises(DesignError, match=r"operating.crank_speed = 1e\+06 rpm"):
        design_from_dict(_data(**{"operating.crank_speed": "1e6 rpm"}))
    # 288 as a plain number is 288 rad/s = 2750.2 rpm: above 1500 rpm synchronous, warned with the rpm meant
    with pytest.warns(DesignWarning, match=r"2750\.2 rpm is above the motor's synchronous speed 1500 rpm.*\"288 rpm\""):
        design_from_dict(_data(**{"operating.crank_speed": 288}))


# ------------------------------------------------------------------ conditioning (§5)
def test_part_scales_match_hand_formulas():
    d = load_preset("paper-1links")
    scales = {what: w2 for w2, field, what in _part_scales(d)}
    lk = d.linkage.coupler
    mat = lk.material
    E = 0.6 * 230e9 + 0.4 * 2 * 1.26e9 * 1.35  # rule of mixtures, E_m = 2 G_m (1 + nu_m)
    rho = 0.6 * 1760 + 0.4 * 1360
    EI_rhoA = E * 0.02 * 0.005**3 / 12 / (rho * 0.02 * 0.005)
    first = next(w for k, w in scales.items() if k.startswith("the coupler's first bending"))
    assert first == pytest.approx(12.36 * EI_rhoA / 0.585**4, rel=1e-12)
    assert mat.density == pytest.approx(rho, rel=1e-15)
    spread = max(scales.values()) / min(scales.values())
    assert 1e6 < spread < 1e7 < MAX_EIGENVALUE_SPREAD


def test_ill_conditioned_design_names_its_fields():
    data = _data(**{"links.crank.length": "1 mm", "links.coupler.length": "3 mm", "links.rocker.length": "2.5 mm",
                    "linkage.frame_length": "3 mm", "links.crank.thickness": "500 mm",
                    "links.coupler.thickness": "500 mm", "links.rocker.thickness": "500 mm",
                    "motor.shaft.l11": "2 m", "motor.shaft.l12": "2 m", "motor.shaft.l13": "2 m",
                    "motor.shaft.diameter": "1 mm"})
    with pytest.raises(DesignError, match=r"links.crank.thickness, motor.shaft.diameter: .* double precision"):
        design_from_dict(data)


# ------------------------------------------------------------------ bounded work (§5)
def test_mesh_limit_is_checked_before_building():
    d = load_preset("paper-1links")
    big = replace(d, mesh=replace(d.mesh, crank=50, coupler=50, rocker=50))
    from motorlink.model import MotorLinkageSystem

    t0 = time.perf_counter()
    with pytest.raises(DesignError, match=r"150 elements in all; building the system would take about .* limit is 60"):
        MotorLinkageSystem(big)
    assert time.perf_counter() - t0 < 1.0


def test_limits_can_be_lifted(monkeypatch):
    monkeypatch.setenv("MOTORLINK_LIMITS", "off")
    limits.check_kmax(10**6)
    limits.check_angle_count(1e9)
    monkeypatch.setenv("MOTORLINK_LIMITS", "on")
    with pytest.raises(DesignError, match="kmax = 1000000"):
        limits.check_kmax(10**6)


def test_angle_count_checked_before_allocation():
    from motorlink.model.system import parse_angles

    with pytest.raises(DesignError, match=r"3\.6e\+11 crank angles.*2\.62 TiB"):
        parse_angles("0:360:1e-9")  # 3.6e11 * 8 B = 2.62 TiB
    assert len(parse_angles("0:360:0.1")) == 3600  # the limit itself is allowed


def test_kmax_limit_in_check_resonances():
    from motorlink.perturbation.resonance import check_resonances

    with pytest.raises(DesignError, match="kmax = 201"):
        check_resonances(np.array([47.0, 153.0]), 50.0, 4.8, kmax=201)


def test_simulation_shorter_than_a_revolution():
    # 288 rpm: one revolution takes 60/288 = 0.20833 s
    with pytest.raises(DesignError, match=r"duration = 0\.01 s: shorter than one crank revolution .* = 0\.2083 s"):
        limits.check_simulation(0.01, 1000.0, 288 * 2 * math.pi / 60, 20)
    with pytest.raises(DesignError, match=r"1\.2e\+07 samples"):
        limits.check_simulation(120.0, 1e5, 288 * 2 * math.pi / 60, 20)
    limits.check_simulation(60 / 288, 1000.0, 288 * 2 * math.pi / 60, 20)  # exactly one revolution is fine
    # the Python API integrates short spans (min_revolutions=0), but not fewer than 2 samples
    limits.check_simulation(0.008, 1000.0, 288 * 2 * math.pi / 60, 20, min_revolutions=0)
    with pytest.raises(DesignError, match=r"1e-06 output samples; at least 2"):
        limits.check_simulation(1e-9, 1000.0, 288 * 2 * math.pi / 60, 20, min_revolutions=0)
