"""Tests of motorlink.design: units, TOML load/save, validation, MMF estimates, presets.

References are hand values (unit definitions: 1 rev = 2π rad, 1 min = 60 s, 1 g/cm³ =
1000 kg/m³), the paper's Section 4 text numbers written out below, and closed-form
relations (P = T Ω, the law of cosines, complex-number phasor sums) evaluated here
independently of motorlink's code.
"""
from __future__ import annotations

import cmath
import math
import tomllib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from motorlink.design import (
    Design,
    MotorSpec,
    design_from_dict,
    design_to_dict,
    dumps_design,
    estimate_mmf,
    format_quantity,
    list_presets,
    load_design,
    paper_design,
    rated_slip,
    save_design,
    to_si,
    write_preset,
)
from motorlink.design.motor_estimates import mmf_details, with_estimated_mmf
from motorlink.design.presets import preset_text
from motorlink.errors import DesignError, UnitError

MU0 = 4e-7 * math.pi


# ------------------------------------------------------------------------------------- units
@pytest.mark.parametrize(
    "text, dimension, expected",
    [
        ("288 rpm", "angular_speed", 288 * 2 * math.pi / 60),  # = 30.159 rad/s
        ("4.8 Hz", "angular_speed", 2 * math.pi * 4.8),  # rotation frequency, Section 4
        ("30 deg", "angle", math.pi / 6),
        ("1.76 g/cm^3", "density", 1760.0),
        ("210 mm", "length", 0.21),
        ("1.26 GPa", "pressure", 1.26e9),
        ("0.021 kg*m^2", "inertia", 0.021),
        ("4*pi*1e-7 H/m", "permeability", 4e-7 * math.pi),
        ("0.75 kW", "power", 750.0),
        ("50 Hz", "frequency", 50.0),
        ("1500 rpm", "frequency", 25.0),  # n_sync = 60 f/p rpm <-> 25 Hz (NOTES.md item 14)
        ("997 A-turns", "mmf", 997.0),
        ("997 A", "mmf", 997.0),
        ("60 %", "dimensionless", 0.6),
        ("1e4 N*m/rad", "stiffness_rotational", 1e4),
        ("0.7 T", "flux_density", 0.7),
        ("30 rad/s", "frequency", 30 / (2 * math.pi)),
        ("1 kHz", "angular_speed", 2000 * math.pi),
        ("30 rad/s", "angular_speed", 30.0),
        ("1e4 N*m", "stiffness_rotational", 1e4),  # the radian is dimensionless
        ("1 inch", "length", 0.0254),
        ("0.6", "dimensionless", 0.6),  # a bare number as a string is SI
        (0.21, "length", 0.21),  # plain numbers are SI
        (0.5, "angle", 0.5),  # radians
    ],
)
def test_to_si_hand_values(text, dimension, expected):
    assert to_si(text, dimension, "f") == pytest.approx(expected, rel=1e-14)


def test_to_si_288_rpm_literal():
    # 288 rev/min * 2π rad/rev / 60 s/min = 30.159289 rad/s (hand calculation)
    assert to_si("288 rpm", "angular_speed", "operating.crank_speed") == pytest.approx(30.159289, abs=1e-6)
    assert to_si("1.76 g/cm^3", "density", "x") == 1760.0  # no conversion noise


@pytest.mark.parametrize(
    "value, dimension, fragment",
    [
        ("210 kg", "length", 'expected a length (e.g. "210 mm"'),
        ("210 furlongz", "length", "unknown unit"),
        ("210 +", "length", "cannot be parsed"),
        ("", "length", "empty string"),
        ([210], "length", "got type list"),
        (True, "length", "got type bool"),
        ("30 mm", "angle", "expected an angle"),
        ("30 deg", "dimensionless", "angle unit is not allowed"),
        ("5 s", "angular_speed", "expected an angular speed"),
    ],
)
def test_to_si_rejects(value, dimension, fragment):
    with pytest.raises(UnitError) as info:
        to_si(value, dimension, "links.crank.length")
    msg = str(info.value)
    assert msg.startswith("links.crank.length = ")
    assert fragment in msg
    assert isinstance(info.value, ValueError)


def test_wrong_unit_message_names_field_value_and_kind():
    with pytest.raises(UnitError) as info:
        to_si("210 kg", "length", "links.crank.length")
    assert str(info.value).startswith('links.crank.length = \'210 kg\': expected a length (e.g. "210 mm"')


@pytest.mark.parametrize(
    "value, dimension, text",
    [
        (0.21, "length", "210 mm"),
        (1.26e9, "pressure", "1.26 GPa"),
        (288 * 2 * math.pi / 60, "angular_speed", "288 rpm"),
        (math.radians(30), "angle", "30 deg"),
        (1760.0, "density", "1.76 g/cm^3"),
        (750.0, "power", "0.75 kW"),
        (0.25e-3, "length", "0.25 mm"),
    ],
)
def test_format_quantity_readable(value, dimension, text):
    assert format_quantity(value, dimension) == text


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from(["length", "pressure", "angle", "angular_speed", "density", "mmf", "power", "inertia"]),
    st.floats(min_value=1e-6, max_value=1e12, allow_nan=False, allow_infinity=False),
)
def test_format_quantity_round_trip_exact(dimension, value):
    written = format_quantity(value, dimension)
    assert to_si(written, dimension, "x") == value


# ------------------------------------------------------------------------------ MMF estimates
def test_estimate_mmf_reproduces_rated_torque_and_resultant():
    motor = MotorSpec()
    f1, f2, phi = estimate_mmf(motor)
    # Independent references from the paper's Section 4 (1) numbers, written here:
    r1, l01, sigma = 0.075 / 2, 0.080, 1.2 * 0.25e-3
    lam0 = MU0 / sigma
    t_n = 750.0 / (1440 * 2 * math.pi / 60)  # P_N / Omega_N = 4.974 N m
    g1 = math.pi * r1 * l01 * lam0 * f1 * f2 * math.sin(phi)  # Eq. (23) at zero eccentricity
    assert g1 == pytest.approx(t_n, rel=1e-12)
    f_m = 0.7 * sigma / MU0  # B_g sigma / mu0 = 167.1 A
    resultant = abs(f1 + f2 * cmath.exp(1j * phi))  # |F1 + F2| as phasors
    assert resultant == pytest.approx(f_m, rel=1e-12)
    # angle between F1 and the resultant is 90 deg - acos(pf), pf = (P/eta)/(sqrt3 V I)
    pf = (750 / 0.75) / (math.sqrt(3) * 380 * 2.01)
    assert pf == pytest.approx(0.756, abs=5e-4)
    angle = cmath.phase(f1 + f2 * cmath.exp(1j * phi))
    assert angle == pytest.approx(math.pi / 2 - math.acos(pf), rel=1e-12)
    assert math.sin(phi) > 0  # motoring
    # the numbers quoted in the task brief
    assert f1 == pytest.approx(997, abs=1)
    assert f2 == pytest.approx(897, abs=1)
    assert math.degrees(phi) == pytest.approx(172, abs=0.5)


def test_mmf_details_summary_and_frame():
    d = mmf_details(MotorSpec())
    assert "F1m = 997" in str(d)
    frame = d.to_frame()
    assert frame.loc["power_factor [-]", "value"] == pytest.approx(d.power_factor)
    m = with_estimated_mmf(MotorSpec())
    assert (m.stator_mmf, m.rotor_mmf, m.current_phase) == tuple(estimate_mmf(MotorSpec()))


@pytest.mark.parametrize(
    "motor, kwargs, fragment",
    [
        (MotorSpec(rated_current=1.0), {}, "power factor"),  # pf = 1.52 > 1
        (MotorSpec(), {"efficiency": 0.0}, "efficiency"),
        (MotorSpec(), {"air_gap_flux_density": -0.7}, "air_gap_flux_density"),
        (MotorSpec(rated_power=0.0), {}, "motor.rated_power"),
        (MotorSpec(air_gap=-1e-3), {}, "motor.air_gap"),
    ],
)
def test_estimate_mmf_impossible_inputs(motor, kwargs, fragment):
    with pytest.raises(DesignError, match=fragment):
        estimate_mmf(motor, **kwargs)


def test_rated_slip():
    assert rated_slip(MotorSpec()) == pytest.approx((1500 - 1440) / 1500, rel=1e-12)
    with pytest.raises(DesignError, match="slip"):
        rated_slip(MotorSpec(rated_speed=1600 * 2 * math.pi / 60))


# ------------------------------------------------------------------------------------ presets
def test_presets_listed_and_valid():
    names = [n for n, _ in list_presets()]
    assert names == ["paper-1links", "paper-2links"]
    for name in names:
        d = load_design(name)
        assert isinstance(d, Design) and d.problems() == []
        assert d.name == name
    assert paper_design("1-links") == load_design("paper-1links")
    assert paper_design("paper-2links") == paper_design("2-links")
    with pytest.raises(DesignError, match="unknown preset"):
        paper_design("3-links")


@pytest.mark.parametrize("variant, alpha_deg, beta_deg", [("1-links", 30, 30), ("2-links", 53, 47)])
def test_presets_match_paper_text(variant, alpha_deg, beta_deg):
    """Section 4 (1)-(4) of the paper, numbers written from its text."""
    d = paper_design(variant)
    m = d.motor
    assert m.core_length == pytest.approx(80e-3)  # L01 = 80 mm
    assert m.stator_inner_diameter == pytest.approx(75e-3)  # D1 = 75 mm
    assert m.air_gap == pytest.approx(0.25e-3)  # delta0 = 0.25 mm
    assert m.permeability == pytest.approx(4 * math.pi * 1e-7)  # mu0
    assert m.saturation == pytest.approx(1.2)  # k_mu
    assert m.pole_pairs == 2
    assert m.rotor_mass == pytest.approx(2.93)
    assert m.rotor_inertia == pytest.approx(0.021)
    assert m.supply_frequency == pytest.approx(50.0)
    assert m.slip == pytest.approx(0.04)
    assert m.rated_power == pytest.approx(750.0)
    assert m.rated_voltage == pytest.approx(380.0)
    assert m.rated_current == pytest.approx(2.01)
    assert m.rated_speed * 60 / (2 * math.pi) == pytest.approx(1440.0)
    assert m.synchronous_speed / (2 * math.pi) == pytest.approx(25.0)  # "omega0 = 25 Hz"
    assert d.magnetic_frequency / (2 * math.pi) == pytest.approx(50.0)  # Omega0 = 2 omega0 = 50 Hz
    f1, f2, phi = estimate_mmf(m)
    assert (m.stator_mmf, m.rotor_mmf, m.current_phase) == pytest.approx((f1, f2, phi), rel=1e-12)
    lk = d.linkage
    for link, length in (("crank", 210), ("coupler", 585), ("rocker", 430)):
        spec = getattr(lk, link)
        assert spec.length == pytest.approx(length * 1e-3)
        assert spec.width == pytest.approx(20e-3) and spec.thickness == pytest.approx(5e-3)
        assert spec.bending_side == "thickness"
        mat = spec.material
        assert math.degrees(mat.braid_angle) == pytest.approx(alpha_deg)
        assert math.degrees(mat.braid_angle_beta) == pytest.approx(beta_deg)
        assert mat.fibre_volume_fraction == pytest.approx(0.6)
        assert mat.micromechanics == "chamis"
        assert mat.matrix.shear_modulus == pytest.approx(1.26e9)
        assert mat.matrix.poisson == pytest.approx(0.35)
        assert mat.matrix.density == pytest.approx(1360.0)
        assert mat.fibre.poisson_12 == pytest.approx(0.25)
        assert mat.fibre.density == pytest.approx(1760.0)
        assert (mat.fibre.longitudinal_modulus, mat.fibre.transverse_modulus) == pytest.approx((230e9, 15e9))
        assert (mat.fibre.shear_modulus_12, mat.fibre.shear_modulus_23) == pytest.approx((15e9, 7e9))
        # rho = 0.6 * 1.76 + 0.4 * 1.36 g/cm^3 = 1.60 g/cm^3 (NOTES.md item 8)
        assert mat.density == pytest.approx(1600.0)
    assert lk.frame_length == pytest.approx(600e-3)
    assert (lk.assembly, lk.crank_root, lk.rocker_root) == ("open", "clamped", "pinned")
    assert d.operating.crank_speed / (2 * math.pi) == pytest.approx(4.8)  # 288 rpm = 4.8 Hz
    assert (d.mesh.crank, d.mesh.coupler, d.mesh.rocker) == (1, 2, 2)
    assert d.options.eccentricity_order == 2


@pytest.mark.parametrize("name", ["paper-1links", "paper-2links"])
def test_round_trip_presets(tmp_path, name):
    d = load_design(name)
    path = save_design(d, tmp_path / f"{name}.toml")
    back = load_design(path)
    assert back == d
    assert design_from_dict(tomllib.loads(dumps_design(d))) == d


def test_round_trip_with_link_material_override(tmp_path):
    data = tomllib.loads(preset_text("paper-1links"))
    data["links"]["rocker"]["material"] = {"braid_angle": "45 deg", "fibre": {"density": "1.8 g/cm^3"}}
    d = design_from_dict(data)
    assert d.linkage.rocker.material.braid_angle == pytest.approx(math.pi / 4)
    assert d.linkage.rocker.material.fibre.density == 1800.0
    assert d.linkage.rocker.material.braid_angle_beta == d.linkage.crank.material.braid_angle_beta
    out = design_to_dict(d)
    assert out["links"]["rocker"]["material"] == {"braid_angle": "45 deg", "fibre": {"density": "1.8 g/cm^3"}}
    assert "material" not in out["links"]["crank"]
    assert load_design(save_design(d, tmp_path / "x.toml")) == d


def test_minimal_file_uses_spec_defaults(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(
        '[links.crank]\nlength = "210 mm"\n[links.coupler]\nlength = "585 mm"\n'
        '[links.rocker]\nlength = "430 mm"\n[linkage]\nframe_length = "0.6 m"\n'
    )
    d = load_design(path)
    assert d.name == "mine"
    assert d.motor == MotorSpec()
    assert d.linkage.coupler.length == pytest.approx(0.585)


def test_write_preset(tmp_path):
    path = write_preset("paper-2links", tmp_path / "d.toml")
    assert "# F1m" in path.read_text() or "F1m" in path.read_text()
    assert load_design(path) == paper_design("2-links")
    with pytest.raises(FileExistsError):
        write_preset("paper-2links", path)
    write_preset("paper-1links", path, overwrite=True)
    assert load_design(path) == paper_design("1-links")


def test_load_design_bad_files(tmp_path):
    with pytest.raises(DesignError, match="no such file and not a preset"):
        load_design("paper-3links")
    bad = tmp_path / "bad.toml"
    bad.write_text("[motor\n")
    with pytest.raises(DesignError, match="invalid TOML"):
        load_design(bad)


# ------------------------------------------------------------------------------- validation
def _modified(edit):
    data = tomllib.loads(preset_text("paper-1links"))
    edit(data)
    return data


@pytest.mark.parametrize(
    "edit, expected",
    [
        (lambda d: d["links"]["crank"].update(length="-210 mm"), "links.crank.length = -0.21 m: must be a finite number > 0"),
        (lambda d: d["material"].update(fibre_volume_fraction=1.2), "material.fibre_volume_fraction = 1.2: must lie in (0, 1)"),
        (lambda d: d["material"].update(braid_angle="95 deg"), "material.braid_angle = 95 deg: must lie in (0 deg, 90 deg)"),
        # crank 430 mm: 0.43 + 0.6 > 0.585 + 0.43, the loop cannot close at 180 deg
        (lambda d: d["links"]["crank"].update(length="430 mm"), "crank cannot turn"),
        (lambda d: d["links"]["crank"].update(lenght="210 mm"), 'links.crank.lenght: unknown key; did you mean "length"?'),
        (lambda d: d["links"]["crank"].update(length="210 kg"), "links.crank.length = '210 kg': expected a length"),
        (lambda d: d["mesh"].update(crank="one"), "mesh.crank = 'one': must be an integer"),
        (lambda d: d["options"].update(include_motor="yes"), "options.include_motor = 'yes': must be true or false"),
        (lambda d: d["links"]["coupler"].pop("length"), "links.coupler.length: missing (required"),
        (lambda d: d.update(motor=3), "motor = 3: must be a table [motor]"),
        (lambda d: d["links"]["rocker"].update(material={"poisson": 0.3}), 'links.rocker.material.poisson: unknown key'),
        (
            lambda d: d["links"]["rocker"].update(material={"fibre": {"density": "-1 g/cm^3"}}),
            "links.rocker.material.fibre.density = -1000.0: must be a finite number > 0",
        ),
    ],
)
def test_bad_inputs_raise(edit, expected):
    with pytest.raises(DesignError) as info:
        design_from_dict(_modified(edit))
    assert any(expected in p for p in info.value.problems), info.value.problems
    assert len(info.value.problems) == 1, info.value.problems


def test_not_a_table():
    with pytest.raises(DesignError) as info:
        design_from_dict(3)
    assert info.value.problems == ["design = 3: must be a table [design], got type int"]
    with pytest.raises(DesignError) as info:
        design_from_dict({"links": 3, "linkage": {"frame_length": 0.6}})
    assert info.value.problems == ["links = 3: must be a table [links], got type int"]


def test_missing_everything_reports_each_required_field():
    with pytest.raises(DesignError) as info:
        design_from_dict({})
    assert [p.split(":")[0] for p in info.value.problems] == [
        "links.crank.length",
        "links.coupler.length",
        "links.rocker.length",
        "linkage.frame_length",
    ]


def test_four_problems_reported_at_once():
    def edit(d):
        d["links"]["crank"]["length"] = -1
        d["material"]["matrix"]["poisson"] = 0.7
        d["operating"]["crank_speed"] = "288 kg"
        d["motor"]["airgap"] = "0.3 mm"

    with pytest.raises(DesignError) as info:
        design_from_dict(_modified(edit))
    problems = info.value.problems
    assert len(problems) == 4, problems
    expected = [
        "links.crank.length = -1",
        "material.matrix.poisson = 0.7",  # reported once, not once per link
        "operating.crank_speed = '288 kg': expected an angular speed",
        'motor.airgap: unknown key; did you mean "air_gap"?',
    ]
    for fragment in expected:
        assert any(p.startswith(fragment) for p in problems), (fragment, problems)
    assert "4 problems" in str(info.value)


# ---------------------------------------------------------------------------- TOML writing
def test_design_to_dict_is_readable():
    out = design_to_dict(paper_design("1-links"))
    assert out["links"]["crank"]["length"] == "210 mm"
    assert out["material"]["fibre"]["longitudinal_modulus"] == "230 GPa"
    assert out["material"]["braid_angle"] == "30 deg"
    assert out["operating"]["crank_speed"] == "288 rpm"
    assert out["motor"]["rated_power"] == "0.75 kW"
    assert "magnetic_frequency" not in out["operating"]  # None: taken from the motor


def test_dumps_strings_survive_tomllib():
    d = paper_design("1-links").with_(description='a "quoted"\nline \\ ß \x7f\t end', name="x y")
    text = dumps_design(d)
    back = design_from_dict(tomllib.loads(text))  # tomllib is the independent reader
    assert back.description == d.description and back.name == "x y"
    assert back == d


@settings(max_examples=25, deadline=None)
@given(
    alpha=st.floats(min_value=1.0, max_value=89.0),
    vf=st.floats(min_value=0.05, max_value=0.95),
    speed=st.floats(min_value=1.0, max_value=1000.0),  # rad/s; above 10000 rpm is implausible (issue 12)
    stiffness=st.floats(min_value=1.0, max_value=1e9),
    order=st.integers(min_value=0, max_value=12),
)
def test_round_trip_random_designs(alpha, vf, speed, stiffness, order):
    data = tomllib.loads(preset_text("paper-2links"))
    data["material"].update(braid_angle=math.radians(alpha), fibre_volume_fraction=vf)
    data["links"]["coupler"]["material"] = {"braid_angle_beta": f"{alpha} deg"}
    data["operating"]["crank_speed"] = speed
    data["linkage"].update(crank_root="spring", crank_root_stiffness=stiffness)
    data["options"]["eccentricity_order"] = order
    d = design_from_dict(data)
    assert design_from_dict(tomllib.loads(dumps_design(d))) == d


def test_mmf_plot_closes_the_triangle(tmp_path):
    fig, ax = mmf_details(MotorSpec()).plot(tmp_path / "mmf")
    assert (tmp_path / "mmf.png").is_file()
    lines = ax.get_lines()
    x, y = lines[1].get_xydata()[-1]  # tip of F1 + F2
    assert math.hypot(x, y) == pytest.approx(0.7 * 1.2 * 0.25e-3 / MU0, rel=1e-12)  # B_g sigma / mu0
