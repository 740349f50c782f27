"""Fault and bad-input campaign against the CLI and the Python API (issue 12).

A hostile or careless user's inputs: design files (units, injection payloads, huge
exponents, unit-less numbers, implausible values, missing MMFs), property-based fuzzing
of the numeric fields, oscillator files, CLI option values, output folders and files,
interruption and concurrent runs.  Each case has an expected outcome and is counted as

* ``clean error`` -- exit status 1 (2 for argparse usage errors), one ``motorlink CMD:
  error:`` line that names the input (the field, option or file given in the case),
  no traceback, no "internal error", no side effect;
* ``correct result`` -- exit status 0 and the result checked (finite, positive,
  ordered frequencies; the same numbers as a reference run; files where they belong);
* ``defect`` -- anything else: a traceback, "internal error", a hang (over the case's
  time limit), bad input accepted, an error that does not name the input, a wrong result,
  a file overwritten or created unasked.

The default run (fast: every case fails or finishes in about a second) covers most
classes; the long part (``@pytest.mark.slow``: full analyses, Ctrl-C, concurrent runs,
property-based fuzzing through the model) is run by CI's slow job.  Each test asserts that
its batch has no defect and records its counts; ``MOTORLINK_CAMPAIGN_OUT=FILE`` writes
them as JSON (the numbers in docs/validation.md come from there).
"""
from __future__ import annotations

import contextlib
import io
import json
import math
import os
import signal
import subprocess
import sys
import time
import tomllib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import pytest

from motorlink.cli import main
from motorlink.design.io import dumps_toml
from motorlink.design.presets import preset_text

ROOT = Path(__file__).resolve().parents[1]
OSC = ROOT / "examples" / "oscillators" / "duffing_primary.toml"
COUNTS: dict[str, Counter] = {}


# ------------------------------------------------------------------------------ harness
@dataclass
class Case:
    """One input and its expected outcome.

    ``argv`` may contain ``{tmp}`` (the case's folder).  ``files``: name -> text or bytes
    written first.  ``expect``: ``"error"`` (``names`` must all appear in stderr) or
    ``"ok"`` (``check(stdout, stderr, tmp)`` returns None or what is wrong).
    ``after(tmp)`` returns None or a side effect found.
    """

    id: str
    argv: list[str]
    expect: str = "error"
    names: tuple[str, ...] = ()
    files: dict[str, Any] = field(default_factory=dict)
    setup: Callable[[Path], None] | None = None
    check: Callable[[str, str, Path], str | None] | None = None
    after: Callable[[Path], str | None] | None = None
    timeout: int = 30


class _Timeout(BaseException):  # not an Exception: main() must not catch it
    pass


def _alarm(signum, frame):
    raise _Timeout


def run_cli(argv: list[str], timeout: int) -> tuple[int | None, str, str, float]:
    """``motorlink argv`` in this process: (exit status or None on timeout, stdout, stderr, s)."""
    out, err = io.StringIO(), io.StringIO()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(timeout)
    t0 = time.perf_counter()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = main(argv)
            except SystemExit as exc:  # argparse usage errors
                rc = exc.code if isinstance(exc.code, int) else 2
    except _Timeout:
        rc = None
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    return rc, out.getvalue(), err.getvalue(), time.perf_counter() - t0


def outcome(case: Case, tmp: Path) -> str:
    """``"clean error"``, ``"correct result"`` or ``"defect: <why>"``.

    ``expect="either"``: a correct result, or a clean error that names a design field."""
    tmp.mkdir(parents=True, exist_ok=True)
    for name, content in case.files.items():
        p = tmp / name
        p.parent.mkdir(parents=True, exist_ok=True)
        (p.write_bytes if isinstance(content, bytes) else p.write_text)(content)
    if case.setup:
        case.setup(tmp)
    argv = [a.replace("{tmp}", str(tmp)) for a in case.argv]
    cwd = os.getcwd()
    os.chdir(tmp)
    try:
        rc, out, err, _ = run_cli(argv, case.timeout)
    finally:
        os.chdir(cwd)
    if os.environ.get("MOTORLINK_CAMPAIGN_VERBOSE"):
        print(f"--- {case.id}: exit {rc}\n{err.strip()[:500]}")
    if rc is None:
        return f"defect: no answer within {case.timeout} s"
    if "Traceback" in err or "internal error" in err:
        return f"defect: {err.strip().splitlines()[0] if err.strip() else 'traceback'}"
    side = case.after(tmp) if case.after else None
    if side:
        return f"defect: side effect: {side}"
    if case.expect == "either" and rc != 0:  # a correct result, or an error naming a design field
        if rc == 1 and "error:" in err and any(f in err for f in DESIGN_FIELDS):
            return "clean error"
        return f"defect: exit {rc}, the error names no design field: {err.strip()[:300]!r}"
    if case.expect == "error":
        if rc == 0:
            return "defect: bad input accepted (exit 0)"
        if rc not in (1, 2) or "error:" not in err:
            return f"defect: exit {rc} without an error line: {err[:200]!r}"
        missing = [n for n in case.names if n not in err]
        if missing:
            return f"defect: the error does not name {missing}: {err.strip()[:300]!r}"
        return "clean error"
    if rc != 0:
        return f"defect: exit {rc}: {err.strip()[:300]!r}"
    problem = case.check(out, err, tmp) if case.check else None
    return f"defect: wrong result: {problem}" if problem else "correct result"


def run_batch(name: str, cases: list[Case], tmp_path: Path) -> Counter:
    counts: Counter = Counter()
    defects = []
    for i, case in enumerate(cases):
        res = outcome(case, tmp_path / f"c{i:03d}")
        counts["defect" if res.startswith("defect") else res] += 1
        if res.startswith("defect"):
            defects.append(f"{case.id}: {res}")
    COUNTS[name] = counts
    _write_counts()
    assert not defects, f"{len(defects)} defect(s) of {len(cases)} cases:\n" + "\n".join(defects)
    return counts


def _write_counts() -> None:
    target = os.environ.get("MOTORLINK_CAMPAIGN_OUT")
    if target:
        old = json.loads(Path(target).read_text()) if Path(target).is_file() else {}
        old.update({k: dict(v) for k, v in COUNTS.items()})
        Path(target).write_text(json.dumps(old, indent=1, sort_keys=True))


# ------------------------------------------------------------------------------ inputs
def preset(name: str = "paper-1links") -> dict:
    return tomllib.loads(preset_text(name))


def design_text(changes: dict[str, Any] | None = None, drop: tuple[str, ...] = (), base: str = "paper-1links") -> str:
    """The preset's TOML with dotted-path ``changes`` applied and ``drop`` paths removed."""
    data = preset(base)
    for path in drop:
        *head, last = path.split(".")
        t = data
        for k in head:
            t = t[k]
        t.pop(last, None)
    for path, value in (changes or {}).items():
        *head, last = path.split(".")
        t = data
        for k in head:
            t = t.setdefault(k, {})
        t[last] = value
    return dumps_toml(data)


def osc_text(equation: str | None = None, detuning: str | None = None) -> str:
    """The Duffing example with its equation or detuning line replaced (JSON strings are TOML strings)."""
    lines = OSC.read_text().splitlines()
    for i, line in enumerate(lines):
        if equation is not None and line.startswith("equations ="):
            lines[i] = f"equations = [{json.dumps(equation)}]"
        if detuning is not None and line.startswith("detuning ="):
            lines[i] = f"detuning = {json.dumps(detuning)}"
    text = "\n".join(lines) + "\n"
    tomllib.loads(text)  # still valid TOML
    return text


def no_file(name: str) -> Callable[[Path], str | None]:
    return lambda tmp: f"{name} was created" if (tmp / name).exists() else None


def unchanged(name: str, content: str) -> Callable[[Path], str | None]:
    def check(tmp: Path) -> str | None:
        p = tmp / name
        return None if p.is_file() and p.read_text() == content else f"{name} was changed or removed"
    return check


def json_frequencies(out: str, err: str, tmp: Path) -> str | None:
    """``modes --json``: every frequency finite, > 0 and ascending per angle."""
    data = json.loads(out)
    rows = data["frequency_hz"]
    for row in rows:
        if not all(isinstance(f, float) and math.isfinite(f) and f > 0 for f in row) or row != sorted(row):
            return f"frequencies {row}"
    return None


def _design_fields() -> list[str]:
    from motorlink.design.io import SCHEMA

    out = []

    def walk(node, prefix):
        for k, v in node.items():
            if isinstance(v, dict):
                walk(v, prefix + k + ".")
            else:
                out.append(prefix + k)

    walk(SCHEMA, "")
    return out


DESIGN_FIELDS = _design_fields()
_REFERENCE: dict[str, list] = {}


def same_frequencies_as_preset(out: str, err: str, tmp: Path) -> str | None:
    """A design whose MMFs are estimated must give the preset's numbers: the preset's F1m, F2m,
    phi were computed by motorlink.design.motor_estimates.estimate_mmf from the same ratings
    (preset file comment), so the two are the same model to round-off (rel 1e-9)."""
    if "estimated from the ratings" not in err:
        return "no warning saying the MMFs were estimated"
    if "ref" not in _REFERENCE:
        rc, ref, _, _ = run_cli(["modes", "paper-1links", "--angles", "0,90", "--count", "4", "--json"], 60)
        _REFERENCE["ref"] = json.loads(ref)["frequency_hz"]
    got = json.loads(out)["frequency_hz"]
    for a, b in zip(got, _REFERENCE["ref"]):
        if any(abs(x - y) > 1e-9 * abs(y) for x, y in zip(a, b)):
            return f"{got} != preset {_REFERENCE['ref']}"
    return None


# Bad values for a field of each kind, with what the message must contain besides the field.
_BAD_COMMON = [
    # "{u}" is the field's own unit, so that only the fault named is wrong
    ("10**10**10 {u}", "exponent"), ("1 {u}**1000", "exponent"), ("9" * 300 + " {u}", "longer than"),
    ("__import__('os').makedirs('PWNED') {u}", "not allowed"), ("1 {u}; import os", "not allowed"),
    ("", "empty"), ("nan", ""), ("inf", ""), (True, "type bool"), ([1, 2], "type list"), ("1e400 {u}", "finite"),
]
FIELDS = {  # field -> (bare unit, wrong-dimension value, implausible plain SI number, out-of-range value)
    "links.crank.length": ("mm", "2 kg", 210, "-5 mm"),
    "links.coupler.width": ("mm", "20 s", 20, "0 mm"),
    "links.rocker.thickness": ("mm", "5 N", "1e-6 mm", "-1 mm"),
    "linkage.frame_length": ("m", "0.6 Hz", 600, "-0.6 m"),
    "motor.shaft.l12": ("mm", "70 A", 1.9e-273, "-70 mm"),
    "motor.shaft.diameter": ("mm", "20 Pa", 20, "0 m"),
    "motor.air_gap": ("mm", "0.25 T", "40 mm", "-0.25 mm"),
    "operating.crank_speed": ("rpm", "288 m", "1e6 rpm", "-288 rpm"),
    "motor.rated_speed": ("rpm", "1440 kg", "1600 rpm", "0 rpm"),
    "motor.rated_current": ("A", "2.01 V", "0.5 A", "-2 A"),
    "material.fibre.longitudinal_modulus": ("GPa", "230 kg", "", "-230 GPa"),
    "material.braid_angle": ("deg", "30 m", "", "95 deg"),
}


def design_field_cases() -> list[Case]:
    cases = []
    for path, (bare, wrong_dim, implausible, out_of_range) in FIELDS.items():
        values = [(bare, "no number"), (wrong_dim, "expected"), (out_of_range, "")] + [
            (v.replace("{u}", bare) if isinstance(v, str) else v, said) for v, said in _BAD_COMMON]
        if implausible != "":
            values.append((implausible, ""))
        for value, said in values:
            names = (path,) + ((said,) if said else ())
            if path.startswith("material.") and isinstance(value, str) and value in ("nan", "inf"):
                names = (path,)
            cases.append(Case(f"{path}={value!r:.40}", ["material", "{tmp}/d.toml"], names=names,
                              files={"d.toml": design_text({path: value})}, after=no_file("PWNED")))
    return cases


def physics_default_cases() -> list[Case]:
    modes = ["modes", "{tmp}/d.toml", "--angles", "0,90", "--count", "4", "--json"]
    return [
        Case("no stator/rotor MMF: estimated and said", modes, "ok",
             files={"d.toml": design_text(drop=("motor.stator_mmf", "motor.rotor_mmf", "motor.current_phase"))},
             check=same_frequencies_as_preset),
        Case("only stator_mmf", ["material", "{tmp}/d.toml"], names=("motor.rotor_mmf", "missing"),
             files={"d.toml": design_text(drop=("motor.rotor_mmf", "motor.current_phase"))}),
        Case("MMFs without phase", ["material", "{tmp}/d.toml"], names=("motor.current_phase", "missing"),
             files={"d.toml": design_text(drop=("motor.current_phase",))}),
        Case("no [motor]: said", modes, "ok", files={"d.toml": design_text(drop=("motor",))},
             check=lambda o, e, t: None if "no [motor] table" in e and "estimated" in e else "no warning"),
        Case("MMF not estimable (pf > 1)", ["material", "{tmp}/d.toml"], names=("motor.rated_current", "power factor"),
             files={"d.toml": design_text({"motor.rated_current": "0.5 A"},
                                          drop=("motor.stator_mmf", "motor.rotor_mmf", "motor.current_phase"))}),
        Case("crank speed above synchronous: warned", ["material", "{tmp}/d.toml"], "ok",
             files={"d.toml": design_text({"operating.crank_speed": 288})},
             check=lambda o, e, t: None if "operating.crank_speed" in e and "288 rpm" in e else "no warning"),
        Case("unit-less lengths read as metres", ["material", "{tmp}/d.toml"],
             names=("links.crank.length = 210 m", "210 mm", "links.coupler.length = 585 m"),
             files={"d.toml": design_text({"links.crank.length": 210, "links.coupler.length": 585,
                                           "links.rocker.length": 430, "linkage.frame_length": 600})}),
        Case("rated speed above synchronous", ["material", "{tmp}/d.toml"], names=("motor.rated_speed", "1500 rpm"),
             files={"d.toml": design_text({"motor.rated_speed": "1600 rpm"})}),
        Case("air gap larger than stator radius", ["material", "{tmp}/d.toml"],
             names=("motor.air_gap", "stator inner radius"), files={"d.toml": design_text({"motor.air_gap": "40 mm"})}),
        Case("mesh 50-50-50 (bounded work)", ["modes", "{tmp}/d.toml"], names=("mesh", "150 elements", "limit"),
             files={"d.toml": design_text({"mesh.crank": 50, "mesh.coupler": 50, "mesh.rocker": 50})}),
        Case("mesh 201 (out of range)", ["material", "{tmp}/d.toml"], names=("mesh.crank",),
             files={"d.toml": design_text({"mesh.crank": 201})}),
        Case("stiff short shaft, soft long links (ill-conditioned)", ["modes", "{tmp}/d.toml"],
             names=("motor.shaft.l13", "links.coupler.thickness", "double precision"),
             files={"d.toml": design_text({"links.crank.length": "1 m", "links.coupler.length": "3 m",
                                           "links.rocker.length": "2.5 m", "linkage.frame_length": "3 m",
                                           **{f"links.{k}.{s}": "0.1 mm" for k in ("crank", "coupler", "rocker")
                                              for s in ("width", "thickness")},
                                           "motor.shaft.l13": "1 mm", "motor.shaft.diameter": "500 mm"})}),
        Case("stubby links on a hair-thin shaft (was: 'destabilising magnetic stiffness')", ["modes", "{tmp}/d.toml"],
             names=("links.crank.thickness", "motor.shaft.diameter", "double precision"),
             files={"d.toml": design_text({"links.crank.length": "1 mm", "links.coupler.length": "3 mm",
                                           "links.rocker.length": "2.5 mm", "linkage.frame_length": "3 mm",
                                           **{f"links.{k}.thickness": "500 mm" for k in ("crank", "coupler", "rocker")},
                                           "motor.shaft.l11": "2 m", "motor.shaft.l12": "2 m", "motor.shaft.l13": "2 m",
                                           "motor.shaft.diameter": "1 mm"})}),
        Case("thin section 1e-6 mm (was: 'destabilising magnetic stiffness')", ["modes", "{tmp}/d.toml"],
             names=("links.crank.thickness",), files={"d.toml": design_text({"links.crank.thickness": "1e-6 mm"})}),
        Case("shaft.l12 = 1.9e-273 (was: 'Eigenvalues did not converge')", ["modes", "{tmp}/d.toml"],
             names=("motor.shaft.l12",), files={"d.toml": design_text({"motor.shaft.l12": 1.9e-273})}),
        Case("fibre modulus 401 Pa (was: lamina K < 0, no field)", ["modes", "{tmp}/d.toml"],
             names=("material.fibre.longitudinal_modulus",),
             files={"d.toml": design_text({"material.fibre.longitudinal_modulus": 401})}),
        Case("matrix shear modulus 2e-270 Pa (was: negative eigenvalue)", ["modes", "{tmp}/d.toml"],
             names=("material.matrix.shear_modulus",),
             files={"d.toml": design_text({"material.matrix.shear_modulus": 2.08859904214937e-270})}),
        Case("shaft density 9e237 (was: mass matrix not positive definite)", ["modes", "{tmp}/d.toml"],
             names=("motor.shaft.density",), files={"d.toml": design_text({"motor.shaft.density": 9.07e237})}),
        Case("mmf_pole_pairs 1e30 (was: unnamed)", ["modes", "{tmp}/d.toml"], names=("motor.mmf_pole_pairs",),
             files={"d.toml": design_text({"motor.mmf_pole_pairs": 10**30})}),
        Case("crank too long (Grashof) names the lengths", ["modes", "{tmp}/d.toml"],
             names=("links.crank.length", "linkage.frame_length"), files={"d.toml": design_text({"links.crank.length": 10.0})}),
        Case("unknown key with suggestion", ["material", "{tmp}/d.toml"], names=("links.crank.lenght", "length"),
             files={"d.toml": design_text({"links.crank.lenght": "210 mm"})}),
    ]


def file_cases() -> list[Case]:
    latin1 = design_text().replace("paper-1links", "papér").encode("latin-1")
    return [
        Case("design not UTF-8", ["material", "{tmp}/d.toml"], names=("d.toml", "UTF-8"), files={"d.toml": latin1}),
        Case("design not UTF-8 (modes)", ["modes", "{tmp}/d.toml"], names=("d.toml", "UTF-8"), files={"d.toml": latin1}),
        Case("oscillator file not UTF-8", ["mms", "{tmp}/o.toml"], names=("o.toml", "UTF-8"),
             files={"o.toml": osc_text().replace("Duffing", "Düffing").encode("latin-1")}),
        Case("binary file", ["material", "{tmp}/d.toml"], names=("d.toml",), files={"d.toml": bytes(range(256))}),
        Case("empty design file", ["material", "{tmp}/d.toml"], names=("links.crank.length", "missing"),
             files={"d.toml": ""}),
        Case("invalid TOML", ["material", "{tmp}/d.toml"], names=("d.toml", "invalid TOML"),
             files={"d.toml": "[links\nlength = "}),
        Case("design is a folder", ["material", "{tmp}/sub"], names=("sub",), setup=lambda t: (t / "sub").mkdir()),
        Case("missing design", ["material", "{tmp}/nope.toml"], names=("nope.toml",)),
        Case("design permission denied", ["material", "{tmp}/d.toml"], names=("d.toml", "permission denied"),
             files={"d.toml": design_text()}, setup=_deny_reading),
        Case("oscillator permission denied", ["mms", "{tmp}/o.toml"], names=("o.toml", "ermission denied"),
             files={"o.toml": osc_text()}, setup=_deny_reading),
    ]


_DENIED: set[str] = set()


def _deny_reading(tmp: Path) -> None:
    """Make the case's files unreadable: chmod 000, and, since that does not stop root (CI
    runs as root), the fixture below makes open()/read_text() of these paths raise
    PermissionError(13) as the OS does for other users."""
    for p in tmp.iterdir():
        p.chmod(0o000)
        _DENIED.add(str(p))


@pytest.fixture(autouse=True)
def _permission_denied_for_root(monkeypatch):
    """Files chmod 000 by a case are unreadable even for root: the open builtin raises
    PermissionError (errno 13, as the OS does for other users)."""
    import builtins
    import pathlib

    real_open = builtins.open
    real_io_open = io.open

    def guarded(opener):
        def _open(file, *a, **k):
            if str(file) in _DENIED:
                raise PermissionError(13, "Permission denied", str(file))
            return opener(file, *a, **k)
        return _open

    monkeypatch.setattr(builtins, "open", guarded(real_open))
    monkeypatch.setattr(io, "open", guarded(real_io_open))
    real_read_text = pathlib.Path.read_text
    real_read_bytes = pathlib.Path.read_bytes

    def read_text(self, *a, **k):
        if str(self) in _DENIED:
            raise PermissionError(13, "Permission denied", str(self))
        return real_read_text(self, *a, **k)

    def read_bytes(self, *a, **k):
        if str(self) in _DENIED:
            raise PermissionError(13, "Permission denied", str(self))
        return real_read_bytes(self, *a, **k)

    monkeypatch.setattr(pathlib.Path, "read_text", read_text)
    monkeypatch.setattr(pathlib.Path, "read_bytes", read_bytes)
    yield
    _DENIED.clear()


def option_cases() -> list[Case]:
    P = "paper-1links"
    return [
        Case("--angles 0:360:1e-9", ["modes", P, "--angles", "0:360:1e-9"], names=("angles", "TiB", "limit")),
        Case("--angles 0:360:0", ["modes", P, "--angles", "0:360:0"], names=("angles",)),
        Case("--angles 360:0:10", ["modes", P, "--angles", "360:0:10"], names=("angles",)),
        Case("--angles abc", ["modes", P, "--angles", "abc"], names=("angles",)),
        Case("--angles nan:1:1", ["modes", P, "--angles", "nan:1:1"], names=("angles", "finite")),
        Case("--angles 0:inf:1", ["modes", P, "--angles", "0:inf:1"], names=("angles", "finite")),
        Case("--angles 1:2", ["modes", P, "--angles", "1:2"], names=("angles",)),
        Case("--count 0", ["modes", P, "--count", "0"], names=("count",)),
        Case("--count 10000", ["modes", P, "--count", "10000"], names=("count",)),
        Case("--count x", ["modes", P, "--count", "x"], names=("--count",)),
        Case("modes ok", ["modes", P, "--angles", "0:360:90", "--count", "3", "--json"], "ok", check=json_frequencies),
        Case("--kmax 100000", ["check", P, "--kmax", "100000"], names=("kmax", "limit", "about")),
        Case("--kmax 0", ["check", P, "--kmax", "0"], names=("kmax",)),
        Case("--kmax -3", ["check", P, "--kmax", "-3"], names=("kmax",)),
        Case("--tolerance -1", ["check", "--frequencies", "47,153", "--omega0", "50", "--omega1", "4.8",
                                "--tolerance", "-1"], names=("tolerance",)),
        Case("--tolerance nan", ["check", "--frequencies", "47,153", "--omega0", "50", "--omega1", "4.8",
                                 "--tolerance", "nan"], names=("tolerance",)),
        Case("--frequencies abc", ["check", "--frequencies", "abc", "--omega0", "50", "--omega1", "4.8"],
             names=("--frequencies",)),
        Case("--frequencies nan", ["check", "--frequencies", "47,nan", "--omega0", "50", "--omega1", "4.8"],
             names=("natural_hz",)),
        Case("--frequencies -47", ["check", "--frequencies", "-47", "--omega0", "50", "--omega1", "4.8"],
             names=("natural_hz",)),
        Case("--omega0 -50", ["check", "--frequencies", "47", "--omega0", "-50", "--omega1", "4.8"], names=("omega0",)),
        Case("--omega1 inf", ["check", "--frequencies", "47", "--omega0", "50", "--omega1", "inf"], names=("omega1",)),
        Case("check without input", ["check"], names=("--frequencies",)),
        Case("--duration 1e-9", ["simulate", P, "--duration", "1e-9"], names=("duration", "crank revolution")),
        Case("--duration 0.01", ["simulate", P, "--duration", "0.01"], names=("duration", "crank revolution")),
        Case("--duration 0", ["simulate", P, "--duration", "0"], names=("duration",)),
        Case("--duration -1", ["simulate", P, "--duration", "-1"], names=("duration",)),
        Case("--duration nan", ["simulate", P, "--duration", "nan"], names=("duration",)),
        Case("--duration 1e9", ["simulate", P, "--duration", "1e9"], names=("duration",)),
        Case("frc --range a:b", ["frc", "duffing", "--parameter", "Omega", "--range", "a:b"], names=("range",)),
        Case("frc --range 1", ["frc", "duffing", "--parameter", "Omega", "--range", "1"], names=("range",)),
        Case("frc --parameter nope", ["frc", "duffing", "--parameter", "nope", "--range", "0.5:1.5"],
             names=("nope",)),
        Case("frc --harmonics 0", ["frc", "duffing", "--parameter", "Omega", "--range", "0.5:1.5", "--harmonics", "0"],
             names=("harmonics",)),
        Case("frc --collocation x", ["frc", "duffing", "--parameter", "Omega", "--range", "0.5:1.5",
                                     "--collocation", "x"], names=("collocation",)),
        Case("frc unknown source", ["frc", "nosuch", "--parameter", "Omega", "--range", "0.5:1.5"], names=("nosuch",)),
        Case("frc design without case", ["frc", P], names=("--case",)),
        Case("calibrate --target-hz x", ["calibrate", P, "--target-hz", "x", "--free", "pin_mass"],
             names=("--target-hz",)),
        Case("calibrate --free nope", ["calibrate", P, "--target-hz", "47,153", "--free", "nope"], names=("nope",)),
        Case("mms --order 3", ["mms", str(OSC), "--order", "3"], names=("--order",)),
        Case("mms --case bad", ["mms", str(OSC), "--case", "Omega = ("], names=("case",)),
        Case("unknown preset", ["material", "paper-3links"], names=("paper-3links",)),
        Case("init unknown preset", ["init", "{tmp}/x.toml", "--from", "nope"], names=("nope",), after=no_file("x.toml")),
    ]


def oscillator_cases() -> list[Case]:
    pwn = "__import__('os').makedirs('PWNED')"
    eqs = {
        "import": f"u'' + w0**2*u + {pwn} = 0",
        "attribute": "u'' + u.__class__ = 0",
        "dunder name": "u'' + __builtins__ = 0",
        "lambda": "u'' + (lambda x: x)(u) = 0",
        "comprehension": "u'' + [v for v in (1,)][0] = 0",
        "eval": "u'' + eval('1') = 0",
        "string": "u'' + 'a' = 0",
        "huge exponent": "u'' + u**10**10 = 0",
        "deep nesting": "u'' + " + "(" * 400 + "u" + ")" * 400 + " = 0",
        "very long": "u'' + " + "+".join(["u"] * 20000) + " = 0",
        "unknown function": "u'' + gamma(u) = 0",
        "undefined name": "u'' + w0**2*u + eps*zz*u = 0",
        "semicolon": "u'' + u = 0; import os",
    }
    cases = [Case(f"equation: {k}", ["mms", "{tmp}/o.toml"], names=("equations",), files={"o.toml": osc_text(v)},
                  after=no_file("PWNED")) for k, v in eqs.items()]
    cases.append(Case("detuning names an undefined symbol", ["mms", "{tmp}/o.toml"], names=("detuning", "zeta"),
                      files={"o.toml": osc_text(detuning="Omega = w0 + eps*sigma + zeta")}))
    cases.append(Case("detuning injection", ["mms", "{tmp}/o.toml"], names=("detuning",),
                      files={"o.toml": osc_text(detuning=f"Omega = w0 + eps*sigma + {pwn}")}, after=no_file("PWNED")))
    return cases


def output_cases() -> list[Case]:
    P = "paper-1links"
    mine = "my thesis chapter"
    return [
        Case("analyze into a user's folder", ["analyze", P, "--out", "{tmp}/thesis", "--no-pdf", "--quick"],
             names=("thesis", "not a motorlink output folder"), files={"thesis/ch1.tex": mine},
             after=unchanged("thesis/ch1.tex", mine)),
        Case("analyze into a user's folder with --force", ["analyze", P, "--out", "{tmp}/thesis", "--force", "--quick"],
             names=("thesis", "not a motorlink output folder"), files={"thesis/ch1.tex": mine},
             after=unchanged("thesis/ch1.tex", mine)),
        Case("analyze --out is a file", ["analyze", P, "--out", "{tmp}/f", "--quick"], names=("f", "is a file"),
             files={"f": mine}, after=unchanged("f", mine)),
        Case("analyze --out read-only", ["analyze", P, "--out", "{tmp}/ro/out", "--quick"],
             names=("ro", "read-only"), setup=_read_only_dir),
        Case("calibrate --out exists", ["calibrate", P, "--target-hz", "30,38", "--free", "pin_mass", "--out",
                                        "{tmp}/c.toml"], names=("c.toml", "--force"), files={"c.toml": mine},
             after=unchanged("c.toml", mine)),
        Case("calibrate --out is a folder", ["calibrate", P, "--target-hz", "30,38", "--free", "pin_mass", "--out",
                                             "{tmp}"], names=("is a folder",)),
        Case("mms --latex exists", ["mms", str(OSC), "--latex", "{tmp}/d.tex"], names=("d.tex", "--force"),
             files={"d.tex": mine}, after=unchanged("d.tex", mine)),
        Case("mms design --latex exists", ["mms", P, "--latex", "{tmp}/d.tex"], names=("d.tex", "--force"),
             files={"d.tex": mine}, after=unchanged("d.tex", mine)),
        Case("init exists", ["init", "{tmp}/d.toml"], names=("d.toml", "--force"), files={"d.toml": mine},
             after=unchanged("d.toml", mine)),
        Case("init into a missing folder", ["init", "{tmp}/no/d.toml"], names=("no",)),
        Case("init --force", ["init", "{tmp}/d.toml", "--force"], "ok", files={"d.toml": mine},
             check=lambda o, e, t: None if (t / "d.toml").read_text() == preset_text("paper-1links") else "not written"),
        Case("mms --latex new", ["mms", str(OSC), "--latex", "{tmp}/d.tex"], "ok",
             check=lambda o, e, t: None if "\\" in (t / "d.tex").read_text() else "no LaTeX"),
    ]


def _read_only_dir(tmp: Path) -> None:
    """A folder on which the OS refuses writes (EROFS), for root too: the staging folder's
    creation fails as on a read-only mount."""
    ro = tmp / "ro"
    ro.mkdir()
    _READ_ONLY.add(str(ro))


_READ_ONLY: set[str] = set()


@pytest.fixture(autouse=True)
def _read_only_for_root(monkeypatch):
    import tempfile

    real = tempfile.mkdtemp

    def mkdtemp(*a, dir=None, **k):
        if dir is not None and str(dir) in _READ_ONLY:
            raise OSError(30, "Read-only file system", str(dir))
        return real(*a, dir=dir, **k)

    monkeypatch.setattr(tempfile, "mkdtemp", mkdtemp)
    yield
    _READ_ONLY.clear()


# ------------------------------------------------------------------------------ fast part
def test_design_fields(tmp_path):
    counts = run_batch("design fields", design_field_cases(), tmp_path)
    assert counts["clean error"] >= 150


def test_physics_defaults_and_plausibility(tmp_path):
    run_batch("defaults and plausibility", physics_default_cases(), tmp_path)


def test_files_and_messages(tmp_path):
    run_batch("files and messages", file_cases(), tmp_path)


def test_cli_option_values(tmp_path):
    run_batch("CLI option values", option_cases(), tmp_path)


def test_oscillator_files(tmp_path):
    run_batch("oscillator files", oscillator_cases(), tmp_path)


def test_output_files_and_folders(tmp_path):
    run_batch("output files and folders", output_cases(), tmp_path)


def test_the_harness_detects_defects(tmp_path):
    """The campaign can fail: an accepted bad input, an unnamed input and a side effect are
    counted as defects (a campaign that cannot find defects would prove nothing)."""
    assert outcome(Case("good design expected to fail", ["material", "paper-1links"], names=()), tmp_path / "a") \
        == "defect: bad input accepted (exit 0)"
    assert outcome(Case("wrong name", ["modes", "paper-1links", "--count", "0"], names=("zzz",)),
                   tmp_path / "b").startswith("defect: the error does not name")
    assert outcome(Case("side effect", ["init", "{tmp}/x.toml"], "ok", after=no_file("x.toml")),
                   tmp_path / "c").startswith("defect: side effect")


# ------------------------------------------------------------------------------ long part
def _analyze(out: Path, *extra: str, wait: bool = True) -> subprocess.Popen | subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "motorlink.cli", "analyze", "paper-1links", "--quick", "--no-pdf", "--out", str(out),
           *extra]
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    if wait:
        return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=1200)
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


@pytest.mark.slow
def test_analyze_output_folder_lifecycle(tmp_path):
    """Issue 12 §3 end to end: a first run, a second run beside it (not over it), --force
    replacing it completely, Ctrl-C leaving the old output intact, a concurrent run refused."""
    counts: Counter = Counter()
    defects: list[str] = []

    def record(name: str, ok: bool, what: str) -> None:
        counts["correct result" if ok else "defect"] += 1
        if not ok:
            defects.append(f"{name}: {what}")

    out = tmp_path / "out"
    first = _analyze(out)
    record("first run", first.returncode == 0 and (out / "summary.json").is_file(), first.stderr[-300:])
    (out / "report.tex").write_text((out / "report.tex").read_text() + "% my edit\n")
    second = _analyze(out)
    record("second run goes to out-2", second.returncode == 0 and (tmp_path / "out-2" / "summary.json").is_file()
           and "out-2" in second.stderr and "% my edit" in (out / "report.tex").read_text(), second.stderr[-300:])
    forced = _analyze(out, "--force")
    record("--force refuses a hand-edited folder", forced.returncode == 1 and "report.tex (edited)" in forced.stderr
           and "% my edit" in (out / "report.tex").read_text(), forced.stderr[-300:])
    forced2 = _analyze(tmp_path / "out-2", "--force")
    record("--force replaces an untouched one", forced2.returncode == 0 and not (tmp_path / "out-3").exists(),
           forced2.stderr[-300:])
    # Ctrl-C in the middle of a --force run: the old output stays complete and alone
    before = sorted(p.name for p in (tmp_path / "out-2").rglob("*"))
    proc = _analyze(tmp_path / "out-2", "--force", wait=False)
    for _ in range(600):  # interrupt once it is writing (its staging folder exists), whatever the load
        if any(p.name.startswith(".out-2.motorlink-partial-") for p in tmp_path.iterdir()):
            break
        time.sleep(0.2)
    time.sleep(2)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=300)
    after = sorted(p.name for p in (tmp_path / "out-2").rglob("*"))
    leftovers = [p.name for p in tmp_path.iterdir() if "partial" in p.name or p.name.endswith(".lock")]
    record("Ctrl-C", proc.returncode == 130 and before == after and not leftovers, f"{proc.returncode} {leftovers}")
    # two concurrent runs into one folder: one is refused with a clear message
    a = _analyze(tmp_path / "conc", wait=False)
    for _ in range(600):  # the second run starts while the first holds the lock
        if (tmp_path / ".conc.motorlink.lock").exists():
            break
        time.sleep(0.2)
    b = _analyze(tmp_path / "conc")
    a_out, a_err = a.communicate(timeout=1200)
    record("concurrent run refused", b.returncode == 1 and "another motorlink run" in b.stderr and a.returncode == 0
           and not (tmp_path / "conc-2").exists(), b.stderr[-300:] + a_err[-300:])
    COUNTS["analyze output folders (slow)"] = counts
    _write_counts()
    assert not defects, "\n".join(defects)


def _plausible_model_cases() -> list[Case]:
    """Designs at the edges of the plausible ranges, through the model (modes over the cycle):
    finite, positive, ordered frequencies, or a clean error naming a design field."""
    edges = {
        "links.crank.thickness": ["0.1 mm", "500 mm"], "links.coupler.thickness": ["0.1 mm", "100 mm"],
        "links.coupler.width": ["0.1 mm", "500 mm"], "links.rocker.thickness": ["0.1 mm"],
        "motor.shaft.l12": ["1 mm", "2 m"], "motor.shaft.l11": ["1 mm", "2 m"], "motor.shaft.l13": ["1 mm", "2 m"],
        "motor.shaft.diameter": ["1 mm", "500 mm"], "motor.air_gap": ["0.01 mm", "3 mm"],
        "motor.stator_inner_diameter": ["10 mm", "1 m"], "motor.core_length": ["5 mm", "1 m"],
        "operating.crank_speed": ["0.1 rpm", "10000 rpm"], "linkage.pin_mass": ["0 kg", "100 kg"],
        "linkage.crank_root_stiffness": ["1 N*m/rad", "1e12 N*m/rad"],
    }
    cases = []
    for path, values in edges.items():
        for v in values:
            changes = {path: v}
            if path == "linkage.crank_root_stiffness":
                changes["linkage.crank_root"] = "spring"
            cases.append(Case(f"{path}={v}", ["modes", "{tmp}/d.toml", "--angles", "0:360:60", "--count", "5", "--json"],
                              "either", files={"d.toml": design_text(changes)}, check=json_frequencies, timeout=120))
    return cases


@pytest.mark.slow
def test_plausible_extremes_through_the_model(tmp_path):
    run_batch("plausible extremes through the model (slow)", _plausible_model_cases(), tmp_path)


@pytest.mark.slow
def test_fuzzed_designs_load_cleanly_or_name_the_field(tmp_path):
    """Property-based fuzzing of every numeric field of the design file (hypothesis): a value
    of any type, sign, size or unit is either accepted and gives a model with finite positive
    frequencies, or refused naming the field."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    from motorlink.design import design_from_dict
    from motorlink.design.io import SCHEMA
    from motorlink.errors import DesignError
    from motorlink.model import build_system

    paths = []

    def walk(node, prefix):
        for k, v in node.items():
            if isinstance(v, dict):
                walk(v, prefix + k + ".")
            elif v not in ("str", "bool"):
                paths.append(prefix + k)

    walk({k: v for k, v in SCHEMA.items() if k != "links"}, "")
    for link in ("crank", "coupler", "rocker"):
        paths += [f"links.{link}.{k}" for k in ("length", "width", "thickness")]
    units = ["", " mm", " m", " kg", " rpm", " Hz", " GPa", " deg", " A", " %", " s", " T", " N*m/rad", " kW"]
    numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**30, 10**30))
    values = st.one_of(numbers, st.tuples(numbers, st.sampled_from(units)).map(lambda t: f"{t[0]}{t[1]}"),
                       st.text(max_size=30), st.booleans())
    counts: Counter = Counter()
    defects: list[str] = []

    @settings(max_examples=600, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
    @given(path=st.sampled_from(paths), value=values)
    def one(path, value):
        data = preset()
        *head, last = path.split(".")
        t = data
        for k in head:
            t = t.setdefault(k, {})
        t[last] = value
        try:
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                d = design_from_dict(data)
        except DesignError as exc:
            parent, _, key = path.rpartition(".")
            if path not in str(exc) and not (f"{parent}:" in str(exc) and key in str(exc)):  # "table: key ..." too
                counts["defect"] += 1
                defects.append(f"{path}={value!r}: error does not name the field: {str(exc)[:200]}")
            else:
                counts["clean error"] += 1
            return
        except Exception as exc:  # noqa: BLE001 - anything else is a defect
            counts["defect"] += 1
            defects.append(f"{path}={value!r}: {type(exc).__name__}: {exc}")
            return
        try:
            f = build_system(d).natural_frequencies(0.0, 5)
        except DesignError as exc:
            ok = any(p in str(exc) for p in paths)
            counts["clean error" if ok else "defect"] += 1
            if not ok:
                defects.append(f"{path}={value!r}: model error names no field: {str(exc)[:200]}")
            return
        except Exception as exc:  # noqa: BLE001
            counts["defect"] += 1
            defects.append(f"{path}={value!r}: model: {type(exc).__name__}: {exc}")
            return
        ok = all(math.isfinite(x) and x > 0 for x in f) and list(f) == sorted(f)
        counts["correct result" if ok else "defect"] += 1
        if not ok:
            defects.append(f"{path}={value!r}: frequencies {f}")

    one()
    COUNTS["property-based fuzzing of design fields (slow)"] = counts
    _write_counts()
    assert not defects, f"{len(defects)} defects:\n" + "\n".join(defects[:30])
