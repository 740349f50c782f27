"""Meta-tests that keep the public API honest (STYLE.md: every public name documented,
every module says what it implements, no unknown keyword silently accepted)."""
from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil

import pytest

import motorlink

MODULES = sorted(
    m.name for m in pkgutil.walk_packages(motorlink.__path__, prefix="motorlink.") if not m.name.endswith("__main__")
)


@pytest.mark.parametrize("name", MODULES)
def test_module_has_docstring_and_all(name):
    mod = importlib.import_module(name)
    assert (mod.__doc__ or "").strip(), f"{name} has no module docstring"
    if not hasattr(mod, "__path__"):  # plain modules declare their public names
        assert hasattr(mod, "__all__"), f"{name} has no __all__"


@pytest.mark.parametrize("name", MODULES)
def test_public_names_are_documented(name):
    mod = importlib.import_module(name)
    for attr in getattr(mod, "__all__", []):
        obj = getattr(mod, attr)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            assert (obj.__doc__ or "").strip(), f"{name}.{attr} has no docstring"


def _exported_classes():
    """Every class listed in an ``__all__`` of a motorlink module, once, with the module it is defined in."""
    seen = set()
    for name in MODULES:
        mod = importlib.import_module(name)
        for attr in getattr(mod, "__all__", []):
            obj = getattr(mod, attr)
            if inspect.isclass(obj) and obj.__module__.startswith("motorlink") and obj not in seen:
                seen.add(obj)
                yield obj


def _exported_functions():
    seen = set()
    for name in MODULES:
        mod = importlib.import_module(name)
        for attr in getattr(mod, "__all__", []):
            obj = getattr(mod, attr)
            if inspect.isfunction(obj) and obj.__module__.startswith("motorlink") and obj not in seen:
                seen.add(obj)
                yield obj


def _frozen_dataclasses():
    """The exported dataclasses (specs, options, results): they must be frozen."""
    for cls in _exported_classes():
        if dataclasses.is_dataclass(cls):
            yield cls


def _qualname(obj) -> str:
    return f"{obj.__module__}.{obj.__qualname__}"


_TODO = "not frozen yet (issue 13): making it frozen touches more than its decorator; to do by its module's owner"

#: Exported dataclasses that are not frozen, with the reason. A new mutable result or option fails the test;
#: an entry that has become frozen must be removed from here (the test says so).
NOT_FROZEN: dict[str, str] = {
    "motorlink.numeric.results.FrequencyResponse": "Backbone.from_response builds a backbone by assigning fields of "
                                                   "a copy; a frozen FrequencyResponse needs dataclasses.replace there",
    "motorlink.numeric.results.Backbone": "subclass of FrequencyResponse (a frozen dataclass cannot inherit from a "
                                          "mutable one); frozen together with it",
    "motorlink.reports.analyze.AnalysisResult": _TODO,
}


def test_exported_dataclasses_are_frozen():
    """STYLE.md: specs, options and results are frozen dataclasses (exceptions listed in NOT_FROZEN)."""
    exported = list(_frozen_dataclasses())
    mutable = sorted(_qualname(c) for c in exported if not c.__dataclass_params__.frozen)
    unlisted = [name for name in mutable if name not in NOT_FROZEN]
    assert not unlisted, f"exported dataclasses that are not frozen: {unlisted}"
    frozen_now = sorted(_qualname(c) for c in exported if c.__dataclass_params__.frozen and _qualname(c) in NOT_FROZEN)
    assert not frozen_now, f"frozen now, remove from NOT_FROZEN: {frozen_now}"


def _public_members(cls):
    """(name, object) of the public methods and properties defined by ``cls`` itself."""
    for attr, raw in vars(cls).items():
        if attr.startswith("_"):
            continue
        if isinstance(raw, property):
            yield attr, raw
        elif isinstance(raw, (staticmethod, classmethod)):
            yield attr, raw.__func__
        elif inspect.isfunction(raw):
            yield attr, raw


def test_public_methods_and_properties_have_docstrings():
    """Every public method and property of an exported class says what it does (issue 13). An override
    of a documented base-class method counts as documented (``inspect.getdoc`` inherits it)."""
    missing = sorted(f"{_qualname(cls)}.{attr}" for cls in _exported_classes() for attr, obj in _public_members(cls)
                     if not (inspect.getdoc(obj) or "").strip())
    assert not missing, f"{len(missing)} public methods/properties without a docstring: {missing}"


def _untyped(fn) -> list[str]:
    """Parameters (and the return) of ``fn`` without an annotation."""
    sig = inspect.signature(fn)
    names = [p.name for i, p in enumerate(sig.parameters.values())
             if p.annotation is inspect.Parameter.empty and not (i == 0 and p.name in ("self", "cls"))]
    if sig.return_annotation is inspect.Signature.empty and fn.__name__ != "__init__":
        names.append("return")
    return names


#: Exported functions with an unannotated parameter or return, counted on 2026-12-16 (issue 13). This is a
#: ratchet: the count may only go down (lower it when you annotate one); a new untyped function fails.
UNTYPED_CEILING = 43


def test_public_functions_are_typed():
    """Every exported function annotates its parameters and its return (STYLE.md: type hints)."""
    untyped = sorted(f"{_qualname(fn)}({', '.join(_untyped(fn))})" for fn in _exported_functions() if _untyped(fn))
    assert len(untyped) <= UNTYPED_CEILING, (f"{len(untyped)} exported functions with unannotated parameters or "
                                             f"return (at most {UNTYPED_CEILING} allowed): {untyped}")


def test_specs_reject_unknown_keywords():
    from motorlink.design import specs

    for cls in (specs.Fibre, specs.Matrix, specs.BraidedComposite, specs.ShaftSpec, specs.MotorSpec, specs.Mesh,
                specs.Options, specs.OperatingPoint):
        with pytest.raises(TypeError):
            cls(no_such_field=1)


def test_spec_dataclasses_are_frozen():
    from motorlink.design import specs

    for cls in (specs.Fibre, specs.Matrix, specs.BraidedComposite, specs.LinkSpec, specs.ShaftSpec, specs.MotorSpec,
                specs.Linkage, specs.OperatingPoint, specs.Mesh, specs.Options, specs.Design):
        assert cls.__dataclass_params__.frozen, cls.__name__
