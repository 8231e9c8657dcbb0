"""YAML configuration with ``key=value`` overrides from the command line.

A config is a nested dict. `load_config` reads a YAML file (safe loader only), merges it over
defaults, then applies overrides such as ``train.lr=0.01`` or ``model.channels=[32,64]``; each
override value is parsed as YAML, so numbers, booleans, lists and ``null`` work. When defaults
are given, a key they do not have is refused, which catches typos.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from semgrasp.core.errors import DataError


def parse_override(text: str) -> tuple[list[str], Any]:
    """Split ``a.b.c=value`` into (["a", "b", "c"], parsed value)."""
    key, sep, raw = text.partition("=")
    if not sep or not key.strip():
        raise DataError(None, text, "an override must look like key=value (dots for nesting)")
    keys = [part.strip() for part in key.split(".")]
    if any(not part for part in keys):
        raise DataError(None, text, "empty key segment in override")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError as error:
        raise DataError(None, text, f"value is not valid YAML ({error})") from error
    return keys, value


def merge(
    base: Mapping[str, Any],
    update: Mapping[str, Any],
    *,
    strict: bool,
    source: str | None = None,
    prefix: str = "",
) -> dict[str, Any]:
    """Deep-merge `update` over a copy of `base`; with `strict`, unknown keys are errors."""
    merged = copy.deepcopy(dict(base))
    for key, value in update.items():
        dotted = f"{prefix}{key}"
        if strict and key not in merged:
            known = ", ".join(sorted(map(str, merged))) or "none"
            raise DataError(source, dotted, f"unknown key (known here: {known})")
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = merge(
                merged[key], value, strict=strict, source=source, prefix=f"{dotted}."
            )
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def apply_overrides(
    config: Mapping[str, Any], overrides: Iterable[str], *, strict: bool = False
) -> dict[str, Any]:
    """Apply ``key=value`` overrides in order."""
    result = copy.deepcopy(dict(config))
    for text in overrides:
        keys, value = parse_override(text)
        nested: Any = value
        for key in reversed(keys):
            nested = {key: nested}
        result = merge(result, nested, strict=strict, source="override", prefix="")
    return result


def read_yaml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a YAML mapping with the safe loader; an empty file is an empty mapping."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError as error:
        raise DataError(path, None, "config file not found") from error
    except yaml.YAMLError as error:
        raise DataError(path, None, f"not valid YAML ({error})") from error
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise DataError(path, None, f"the top level must be a mapping, not {type(data).__name__}")
    return data


def load_config(
    path: str | os.PathLike[str] | None = None,
    overrides: Iterable[str] = (),
    *,
    defaults: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Defaults, then the YAML file at `path` (if any), then the overrides."""
    strict = defaults is not None
    config: dict[str, Any] = copy.deepcopy(dict(defaults or {}))
    if path is not None:
        config = merge(config, read_yaml(path), strict=strict, source=str(path))
    return apply_overrides(config, overrides, strict=strict)


def recipe_path(recipe: str, task: str, recipes: Any) -> Path:
    """A recipe name shipped in the folder `recipes` (``<task>-<name>.yaml``: ``paper``,
    ``quick``) or a path to a YAML file."""
    candidate = Path(recipe)
    if candidate.suffix in (".yaml", ".yml"):
        if not candidate.is_file():
            raise DataError(candidate, None, "recipe file not found")
        return candidate
    shipped = recipes / f"{task}-{recipe}.yaml"
    if not shipped.is_file():
        from semgrasp.core.errors import SemgraspError

        known = sorted(
            p.name.removeprefix(f"{task}-").removesuffix(".yaml")
            for p in recipes.iterdir()
            if p.name.startswith(f"{task}-")
        )
        raise SemgraspError(f"unknown recipe {recipe!r} for {task} (shipped: {', '.join(known)})")
    return Path(str(shipped))


def task_config(
    defaults: Mapping[str, Any],
    *,
    task: str,
    recipes: Any,
    recipe: str | os.PathLike[str] | None = None,
    overrides: Iterable[str] = (),
    saved: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """A training task's config: `defaults` ← the recipe (`recipe_path`; or a run's `saved`
    config.yaml) ← ``key=value`` `overrides`. Unknown keys are refused, except the builder
    options under ``model.options`` (a model's own)."""
    config = copy.deepcopy(dict(defaults))
    source = saved if saved is not None else None
    if source is None and recipe is not None:
        source = recipe_path(str(recipe), task, recipes)
    if source is not None:
        config = _merge_checked(config, read_yaml(source), str(source))
    for text in overrides:
        config = _merge_checked(config, apply_overrides({}, [text]), "override")
    return config


def _merge_checked(base: dict[str, Any], update: Mapping[str, Any], source: str) -> dict[str, Any]:
    options = (update.get("model") or {}).get("options")
    stripped = copy.deepcopy(dict(update))
    if options is not None:
        stripped["model"] = {k: v for k, v in stripped["model"].items() if k != "options"}
    merged = merge(base, stripped, strict=True, source=source)
    if options is not None:
        if not isinstance(options, Mapping):
            raise DataError(source, "model.options", "must be a mapping of builder options")
        merged["model"]["options"] = {**merged["model"]["options"], **options}
    return merged
