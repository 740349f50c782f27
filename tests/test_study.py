"""Design studies (motorlink.study): study files, quantities, the serial runner, Zarr store and
resume, NetCDF export, figures.  The Dask runs are in tests/test_study_dask.py."""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from motorlink.errors import DesignError
from motorlink.reports.plotting.study import plot_frequency_bands
from motorlink.study import STATUS, evaluate_design, evaluate_point, load_study, open_results, run, study_from_dict
from motorlink.study import to_netcdf
from motorlink.study.quantities import QuantityOptions, _factor_table, _margins, forcing_filter

from figure_checks import assert_axis_labels, assert_has_line, assert_png, axes_of

FAST = {"modes": 2, "crank_angles": 8}


def small_study(**extra):
    data = {
        "name": "small",
        "design": "paper-1links",
        "grid": [{"field": "material.braid_angle", "values": ["25 deg", "35 deg"]},
                 {"field": "operating.crank_speed", "from": "260 rpm", "to": "300 rpm", "steps": 2}],
        "options": dict(FAST),
    }
    data.update(extra)
    return study_from_dict(data)


def same(a: xr.Dataset, b: xr.Dataset) -> None:
    """Equal point by point (bit for bit: NaN == NaN), compute times left out."""
    names = sorted(n for n in a.data_vars if n != "compute_time")
    assert names == sorted(n for n in b.data_vars if n != "compute_time")
    for n in names:
        x, y = a[n].values, b[n].values
        if x.dtype.kind == "f":
            np.testing.assert_array_equal(x, y, err_msg=n)
        else:
            assert (x == y).all(), n


# ------------------------------------------------------------------ the study file
def test_bad_study_file_names_every_problem_at_once():
    bad = {
        "design": "paper-1links",
        "quantitie": ["frequencies"],
        "grid": [
            {"field": "material.braid_angel", "values": ["20 deg"]},
            {"field": "operating.crank_speed", "from": "200 mm", "to": "300 rpm", "steps": 0},
            {"field": "mesh.crank", "from": 2, "to": 4, "steps": 2},
        ],
        "samples": {"count": 10, "seed": -1,
                    "field": [{"field": "material.fibre_volume_fraction", "distribution": "gauss", "mean": 0.6}]},
        "options": {"modes": 0, "tolerance": 2.0, "colour": 1},
    }
    with pytest.raises(DesignError) as ei:
        study_from_dict(bad)
    text = str(ei.value)
    for needle in ('quantitie: unknown key; did you mean "quantities"?',
                   'material.braid_angel\': not a design field; did you mean "material.braid_angle"?',
                   "grid[1].from = '200 mm'", "grid[1].steps = 0",
                   "grid[2]: from/to/steps need a quantity field; mesh.crank is of kind 'int'",
                   "samples.seed = -1", "samples.field[0].distribution = 'gauss'",
                   "options.modes = 0", "options.tolerance = 2.0", 'options.colour: unknown key'):
        assert needle in text, needle
    assert len(ei.value.problems) >= 10


def test_missing_frc_band_and_bad_design_are_problems():
    with pytest.raises(DesignError) as ei:
        study_from_dict({"design": "no-such-preset", "quantities": ["frc_peak"],
                         "grid": [{"field": "links.crank.length", "values": ["200 mm"]}]})
    text = str(ei.value)
    assert "design 'no-such-preset'" in text and "options.frc_band: missing" in text


def test_grid_units_and_point_order():
    st = small_study()
    ax = st.grid[0]
    np.testing.assert_allclose(ax.values, [25.0, 35.0], rtol=0, atol=1e-12)  # coordinate in the unit written
    assert ax.unit == "deg"
    np.testing.assert_allclose(ax.values_si, np.radians([25.0, 35.0]), rtol=1e-15)
    sp = st.grid[1]
    # 260 rpm = 260 * 2 pi / 60 rad/s (independent conversion)
    np.testing.assert_allclose(sp.values_si, [260 * 2 * math.pi / 60, 300 * 2 * math.pi / 60], rtol=1e-14)
    assert st.shape == (2, 2) and st.dims == ("braid_angle", "crank_speed")
    ov = st.point_overrides(1)  # C order: braid 25 deg, speed 300 rpm
    assert ov["material.braid_angle"] == ax.values_si[0] and ov["operating.crank_speed"] == sp.values_si[1]
    d = st.design(1)
    assert d.linkage.crank.material.braid_angle == ax.values_si[0]
    assert d.operating.crank_speed == sp.values_si[1]


def test_same_seed_same_samples_and_results():
    data = {"design": "paper-1links", "quantities": ["frequencies"], "options": dict(FAST),
            "samples": {"count": 3, "seed": 7, "field": [
                {"field": "material.fibre_volume_fraction", "distribution": "normal", "mean": 0.6, "std": 0.03},
                {"field": "links.coupler.thickness", "distribution": "lognormal", "median": "5 mm", "sigma": 0.05}]}}
    a, b = study_from_dict(data), study_from_dict(data)
    sa, sb = a.samples_si(), b.samples_si()
    for k in sa:
        np.testing.assert_array_equal(sa[k], sb[k])
    # the same generator drawn independently (numpy PCG64, fields in file order)
    rng = np.random.default_rng(7)
    np.testing.assert_allclose(sa["fibre_volume_fraction"], 0.6 + 0.03 * rng.standard_normal(3), rtol=1e-15)
    np.testing.assert_allclose(sa["thickness"], 0.005 * np.exp(0.05 * rng.standard_normal(3)), rtol=1e-15)
    other = study_from_dict({**data, "samples": {**data["samples"], "seed": 8}}).samples_si()
    assert not np.array_equal(other["fibre_volume_fraction"], sa["fibre_volume_fraction"])
    ra, rb = run(a, workers=0, progress=False), run(b, workers=0, progress=False)
    same(ra, rb)
    assert ra.sizes["sample"] == 3 and ra["fibre_volume_fraction"].dims == ("sample",)


# ------------------------------------------------------------------ quantities
def test_resonance_margin_against_hand_computed_detuning():
    """One mode at a constant 10.5 Hz, Omega1 = 1 Hz, forcing only at the 10th harmonic:
    the only forced factor is 10*Omega1, so the margin is |10 - 10.5|/10.5 (closed form)."""
    from motorlink.analysis.design_modal import ModalCoefficients

    N = 12
    w = 2 * math.pi * np.array([10.5])
    F0D = np.zeros((N, 1), complex)
    F0D[9, 0] = 3.0
    z = np.zeros((3, 1, 1))
    c = ModalCoefficients((1,), w, np.array([0.02]), F0D, np.zeros(1), np.zeros(1), z, z, 2 * math.pi, 2 * math.pi * 50)
    tab = _factor_table(1, N)
    forced = forcing_filter(c, 1e-3)
    assert [tab.names[i] for i in range(len(tab.names)) if forced(tab.C[i].astype(int), 0)] == ["10*Omega1"]
    freq = np.full((8, 1), 10.5)
    out = _margins(freq, 50.0, 1.0, tab, forced, 0.05, np.arange(8) * 45.0)
    assert out["resonance_margin"][0] == pytest.approx(0.5 / 10.5, rel=1e-14)
    assert out["margin_factor"][0] == "10*Omega1"
    assert out["in_band_fraction"][0] == 1.0  # 4.8 % < 5 % at every angle
    # a frequency that crosses 10 Hz between two angles: margin 0, in band where within 5 %
    freq2 = np.array([[9.0], [9.6], [10.4], [11.0]])
    out2 = _margins(freq2, 50.0, 1.0, tab, forced, 0.05, np.arange(4) * 90.0)
    assert out2["resonance_margin"][0] == 0.0
    assert out2["in_band_fraction"][0] == pytest.approx(0.5)  # 9.6 and 10.4 Hz are within 5 % of 10
    # no forcing at all: no forced factor, an infinite margin (not NaN)
    c0 = ModalCoefficients((1,), w, np.array([0.02]), 0 * F0D, np.zeros(1), np.zeros(1), z, z, 2 * math.pi, 100.0)
    out3 = _margins(freq, 50.0, 1.0, tab, forcing_filter(c0, 1e-3), 0.05, np.arange(8) * 45.0)
    assert out3["resonance_margin"][0] == math.inf and out3["margin_factor"][0] == ""


def test_response_linear_solve_equals_harmonic_balance_and_modal_rhs():
    """Two methods for the steady state of the paper design's Eq. (36): the exact per-harmonic
    solve and the AFT harmonic balance of motorlink.numeric (Newton); and the parametrised
    right side equals analysis.design_modal.modal_rhs term for term."""
    import casadi as ca

    from motorlink.analysis.design_modal import modal_coefficients, modal_rhs
    from motorlink.design import paper_design
    from motorlink.model import MotorLinkageSystem
    from motorlink.study.quantities import RESPONSE_TERMS, response_parameters, response_problem

    d = paper_design("1-links")
    lin, _, p1 = evaluate_design(d, QuantityOptions(quantities=("response",), modes=3, response_method="linear"))
    hb, _, p2 = evaluate_design(d, QuantityOptions(quantities=("response",), modes=3,
                                                    response_method="harmonic_balance"))
    assert not p1 and not p2
    assert hb["response_error"] < 1e-8 and lin["response_error"] < 1e-12
    np.testing.assert_allclose(hb["response_rms"], lin["response_rms"], rtol=1e-9)
    np.testing.assert_allclose(hb["response_peak"], lin["response_peak"], rtol=1e-9)
    s = MotorLinkageSystem(d)
    c = modal_coefficients(s.modal(3))
    pr, _ = response_problem(3, c.F0D.shape[0], 14)
    ref = modal_rhs(c, epsilon_terms=RESPONSE_TERMS)
    p = response_parameters(c)
    rng = np.random.default_rng(0)
    for _ in range(3):
        t, x = rng.uniform(0, 1), rng.normal(size=6) * 1e-2
        p[0] = c.crank_speed * rng.uniform(0.8, 1.2)
        mine = np.asarray(pr.rhs(t, x, p)).ravel()[3:]
        theirs = np.asarray(ref(t, x[:3], x[3:], ca.DM([p[0], c.magnetic_frequency]))).ravel()
        np.testing.assert_allclose(mine, theirs, rtol=1e-12, atol=1e-12 * np.abs(theirs).max())


def test_unassemblable_designs_are_marked_and_the_study_finishes():
    st = study_from_dict({"design": "paper-1links", "quantities": ["frequencies", "resonance_margin"],
                          "grid": [{"field": "links.crank.length", "values": ["210 mm", "700 mm"]}],
                          "options": dict(FAST)})
    ds = run(st, workers=0, progress=False)
    assert ds["status"].values.tolist() == [STATUS["ok"], STATUS["failed"]]
    reason = str(ds["reason"].values[1])
    assert reason.startswith("DesignError") and "the loop cannot close" in reason, reason
    assert np.all(np.isnan(ds["frequency_min"].values[1]))
    assert ds.study.failures()["reason"].tolist() == [reason]


# ------------------------------------------------------------------ store, resume, export
def test_store_resume_after_a_crash_and_netcdf(tmp_path):
    st = small_study(options={**FAST, "crank_angles": 12})
    ref = run(st, workers=0, progress=False)
    study_file = tmp_path / "s.toml"
    study_file.write_text(
        'name = "small"\ndesign = "paper-1links"\n'
        '[[grid]]\nfield = "material.braid_angle"\nvalues = ["25 deg", "35 deg"]\n'
        '[[grid]]\nfield = "operating.crank_speed"\nfrom = "260 rpm"\nto = "300 rpm"\nsteps = 2\n'
        '[options]\nmodes = 2\ncrank_angles = 12\n')
    out = tmp_path / "out"
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen([sys.executable, "-m", "motorlink.cli", "study", str(study_file), "--workers", "0",
                             "--out", str(out), "--no-progress"], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    store = out / "results.zarr"
    deadline = time.time() + 240
    done = 0
    while time.time() < deadline and proc.poll() is None:
        time.sleep(0.3)
        if (store / "status").exists():
            try:
                done = int(np.count_nonzero(xr.open_zarr(store, consolidated=False)["status"].values))
            except Exception:
                continue
            if done >= 1:
                break
    assert proc.poll() is None, "the study finished before it could be killed: " + proc.stderr.read().decode()
    proc.send_signal(signal.SIGKILL)  # a crash: no clean-up at all
    proc.wait(timeout=30)
    part = open_results(out)
    n_done = int(np.count_nonzero(part["status"].values))
    assert 1 <= n_done < 4
    with pytest.raises(FileExistsError, match="--resume"):
        run(load_study(study_file), workers=0, out=out, progress=False)
    seen = []
    res = run(load_study(study_file), workers=0, out=out, resume=True, progress=False,
              on_batch=lambda d, n: seen.append(d))
    assert len(seen) == 4 - n_done  # only the pending points were computed
    same(res, ref)
    same(open_results(out), ref)
    nc = to_netcdf(res, tmp_path / "r.nc")
    back = xr.open_dataset(nc, engine="scipy").load()
    same(back, ref)
    assert back["braid_angle"].attrs["units"] == "deg" and back["frequency_min"].attrs["units"] == "Hz"
    with pytest.raises(FileExistsError):
        to_netcdf(res, nc)
    with pytest.raises(DesignError, match="another study"):
        run(small_study(options={**FAST, "crank_angles": 16}), workers=0, out=out, resume=True, progress=False)


def test_cli_check_and_bad_file(tmp_path, capsys):
    from motorlink.cli import main

    assert main(["study", "examples/studies/braid_speed_map.toml", "--check"]) == 0
    assert "30 designs" in capsys.readouterr().out
    bad = tmp_path / "bad.toml"
    bad.write_text('design = "paper-1links"\n[[grid]]\nfield = "links.crank.lenght"\nvalues = [1]\n'
                   '[options]\nmodes = 99\n')
    assert main(["study", str(bad)]) == 1
    err = capsys.readouterr().err
    assert "links.crank.lenght" in err and "options.modes = 99" in err
    assert not (Path("study-bad")).exists()  # nothing was run


def test_figures_of_a_map_and_a_sampled_study(tmp_path):
    st = study_from_dict({"name": "figs", "design": "paper-1links", "quantities": ["frequencies", "resonance_margin"],
                          "grid": [{"field": "material.braid_angle", "values": ["25 deg", "30 deg", "35 deg"]},
                                   {"field": "links.crank.length", "values": ["210 mm", "700 mm"]}],
                          "samples": {"count": 2, "seed": 1, "field": [
                              {"field": "material.fibre_volume_fraction", "distribution": "uniform",
                               "low": 0.55, "high": 0.65}]},
                          "options": dict(FAST)})
    ds = run(st, workers=0, progress=False)
    paths = ds.study.plot_all(tmp_path)
    names = sorted(p.name for p in paths)
    assert names == ["frequency_bands.png", "histograms.png", "in_band_map_mode1.png", "in_band_map_mode2.png",
                     "margin_map_mode1.png", "margin_map_mode2.png", "percentile_bands.png"]
    for p in paths:
        assert_png(p)
    # the frequency-band figure shows the study's numbers: per mode the cycle mean against the first grid
    # axis (pooled over the other axis and the samples by their mean), and the crank harmonics k Omega1
    (ax,) = axes_of(plot_frequency_bands(ds))
    x = [d for d in ds["frequency_mean"].dims if d in ("braid_angle", "length")][0]
    pooled = [d for d in ds["frequency_mean"].dims if d not in (x, "mode")]
    mean = ds["frequency_mean"].mean(dim=pooled, skipna=True)
    xv = ds[x].values.astype(float)
    for m in ds["mode"].values:
        assert_has_line(ax, xv, mean.sel(mode=m).values, label=f"mode {m} (band over the crank cycle, mean)")
    assert_has_line(ax, xv, np.full(xv.shape, ds.attrs["crank_speed"] / (2 * math.pi)))  # Omega1 [Hz]
    assert_axis_labels(ax, None, "Hz")
    with pytest.raises(FileExistsError):
        ds.study.plot_all(tmp_path)
    with pytest.raises(DesignError, match="two distinct grid axes"):
        ds.study.margin_map("braid_angle", "braid_angle")
    with pytest.raises(DesignError, match="mode = 9"):
        ds.study.in_band_map(mode=9)


def test_frc_peak_equals_the_response_of_designs_at_those_speeds():
    """frc_peak scales the self-excitation with (Omega1/Omega1_ref)^2 (Eq. 29-30, inertia force at
    constant speed); recomputing the whole design at each crank speed is the independent path."""
    from dataclasses import replace

    from motorlink.design import paper_design

    d = paper_design("1-links")
    sp = np.array([270.0, 285.0, 300.0]) * 2 * math.pi / 60
    v, _, p = evaluate_design(d, QuantityOptions(quantities=("frc_peak",), modes=3, frc_band=(sp[0], sp[-1]),
                                                 frc_points=3))
    assert not p
    peaks = [evaluate_design(replace(d, operating=replace(d.operating, crank_speed=float(s))),
                             QuantityOptions(quantities=("response",), modes=3))[0]["response_peak"] for s in sp]
    np.testing.assert_allclose(v["frc_peak"], max(peaks), rtol=1e-10)
    assert v["frc_peak_speed"] == sp[int(np.argmax(peaks))]


def test_progress_line_shows_done_failures_and_time_left():
    import io

    from motorlink.study.runner import _Progress

    buf = io.StringIO()
    bar = _Progress(10, 0, True, buf)
    bar.t0 -= 2.0  # 2 s ago
    bar.update(4, 1, force=True)
    line = buf.getvalue()
    assert "4/10 done, 1 failed" in line and "designs/s" in line and "ETA 3s" in line, line


@pytest.mark.parametrize("path", sorted(Path("examples/studies").glob("*.toml")))
def test_example_study_files_are_valid(path):
    st = load_study(path)
    assert st.size >= 2 and st.options.quantities


def test_too_large_a_study_is_refused_before_anything_runs():
    with pytest.raises(DesignError, match="at most 1000000"):
        study_from_dict({"design": "paper-1links",
                         "grid": [{"field": "links.crank.length", "from": "200 mm", "to": "220 mm", "steps": 2000},
                                  {"field": "links.coupler.length", "from": "580 mm", "to": "590 mm", "steps": 1000}]})


def test_a_design_file_next_to_the_study_and_a_partial_point(tmp_path):
    """The base design may be a file beside the study; a point whose response cannot be computed
    (an odd coupler mesh has no midpoint node) keeps its frequencies and is marked partial."""
    from motorlink.design import write_preset

    write_preset("paper-1links", tmp_path / "mine.toml")
    f = tmp_path / "s.toml"
    f.write_text('design = "mine.toml"\nquantities = ["frequencies", "response"]\n'
                 '[[grid]]\nfield = "mesh.coupler"\nvalues = [4, 5]\n[options]\nmodes = 2\ncrank_angles = 8\n')
    st = load_study(f)
    assert st.base.name == "paper-1links" and st.grid[0].kind == "int"
    ds = run(st, workers=0, progress=False)
    assert ds["status"].values.tolist() == [STATUS["ok"], STATUS["partial"]]
    assert "midpoint" in str(ds["reason"].values[1])
    assert np.all(np.isfinite(ds["frequency_min"].values)) and np.isnan(ds["response_rms"].values[1])
