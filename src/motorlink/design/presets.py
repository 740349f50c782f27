"""The paper's example designs as presets (Section 4 (1)-(4)).

Each preset is a TOML file under ``motorlink/design/presets/`` read by
:func:`motorlink.design.io.load_design` through :mod:`importlib.resources`, so the
presets exercise the same loader and validation as a user's file.

=================  ==========================================================
``paper-1links``   YS8024 motor + four-bar, 1-links (α = β = 30°)
``paper-2links``   YS8024 motor + four-bar, 2-links (α = 53°, β = 47°)
=================  ==========================================================

Hands a validated :class:`~motorlink.design.specs.Design` to the rest of motorlink.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

from ..errors import DesignError
from ..files import write_new_file
from .io import design_from_dict
from .specs import Design

__all__ = ["Preset", "PRESETS", "list_presets", "paper_design", "load_preset", "preset_text", "write_preset"]


@dataclass(frozen=True)
class Preset:
    """A named design file shipped with motorlink."""

    name: str
    filename: str
    description: str


PRESETS: dict[str, Preset] = {
    p.name: p
    for p in (
        Preset("paper-1links", "paper-1links.toml", "paper Section 4: YS8024 motor + four-bar, 1-links (alpha = beta = 30 deg)"),
        Preset("paper-2links", "paper-2links.toml", "paper Section 4: YS8024 motor + four-bar, 2-links (alpha = 53 deg, beta = 47 deg)"),
    )
}

_VARIANTS = {"1-links": "paper-1links", "2-links": "paper-2links", "1links": "paper-1links", "2links": "paper-2links"}


def list_presets() -> list[tuple[str, str]]:
    """``[(name, one-line description), ...]`` of the shipped presets."""
    return [(p.name, p.description) for p in PRESETS.values()]


def _preset(name: str) -> Preset:
    key = _VARIANTS.get(name, name)
    if key not in PRESETS:
        known = ", ".join(list(PRESETS) + list(_VARIANTS)[:2])
        raise DesignError(f"preset = {name!r}: unknown preset; known: {known}")
    return PRESETS[key]


def preset_text(name: str) -> str:
    """The TOML text of a preset (with its comments)."""
    p = _preset(name)
    return resources.files("motorlink.design").joinpath("presets", p.filename).read_text(encoding="utf-8")


@lru_cache(maxsize=None)
def load_preset(name: str) -> Design:
    """The preset ``name`` (``"paper-1links"``, ``"paper-2links"``; also ``"1-links"``, ``"2-links"``)."""
    p = _preset(name)
    return design_from_dict(tomllib.loads(preset_text(p.name)), name=None)


def paper_design(variant: str = "1-links") -> Design:
    """The paper's example design (Section 4).

    Parameters
    ----------
    variant : ``"1-links"`` (α = β = 30°) or ``"2-links"`` (α = 53°, β = 47°); the preset
        names ``"paper-1links"`` / ``"paper-2links"`` are accepted too.
    """
    return load_preset(variant)


def write_preset(name: str, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write the preset's editable TOML (with comments) to ``path`` (``motorlink init``).

    Raises
    ------
    FileExistsError
        When ``path`` exists and ``overwrite`` is False.
    DesignError
        Unknown preset name.
    """
    text = preset_text(name)
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True (or --force) to replace it")
    return write_new_file(path, text, force=overwrite, what="design file")
