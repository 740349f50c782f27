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


def _frozen_dataclasses():
    for name in MODULES:
        mod = importlib.import_module(name)
        for attr in getattr(mod, "__all__", []):
            obj = getattr(mod, attr)
            if inspect.isclass(obj) and dataclasses.is_dataclass(obj) and obj.__module__ == name:
                yield obj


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
