"""Built-in scenarios (TOML data shipped in this package) and the scenario loader.

A scenario file has a ``[scenario]`` table (``name``, ``description``, optional
``notes``) and one table per parameter section (``[plant]``, ``[environment]``,
``[controller]``, ``[trajectory]``, ``[initial]``, ``[sim]``). Keys left out take the
dataclass defaults of :mod:`semidamp.params`.

Overrides are dotted keys, ``controller.kp2=50``; values are parsed as TOML values
(``inf``, ``true``, ``[1, 2]`` work), and a value that is not valid TOML is taken as a
string (``trajectory.kind=polynomial``).
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import fields
from importlib import resources
from pathlib import Path
from typing import Any

from ..params import SECTIONS, ParameterError, Scenario

__all__ = ["load_scenario", "list_scenarios", "parse_override", "scenario_from_dict", "section_from_table"]


def _builtin_files() -> dict[str, Any]:
    root = resources.files(__name__)
    return {p.name[:-5]: p for p in root.iterdir() if p.name.endswith(".toml")}


def list_scenarios() -> list[tuple[str, str]]:
    """Names and one-line descriptions of the built-in scenarios, sorted by name."""
    out = []
    for name, path in sorted(_builtin_files().items()):
        data = tomllib.loads(path.read_text())
        out.append((name, data.get("scenario", {}).get("description", "")))
    return out


#: The largest scenario file read [bytes] (a shipped one is about 2 kB).
MAX_FILE_BYTES = 1_000_000


def _parse_toml(text: str, what: str) -> dict[str, Any]:
    """TOML to a dict, or a :class:`ParameterError` naming ``what`` (bad syntax, nesting
    too deep for the parser, a number too long to convert)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError("scenario", what, f"invalid TOML: {exc}") from None
    except RecursionError:
        raise ParameterError("scenario", what, "invalid TOML: nested too deeply") from None
    except ValueError as exc:                    # e.g. an integer with more than 4300 digits
        raise ParameterError("scenario", what, f"invalid TOML: {exc}") from None


def parse_override(text: str) -> tuple[str, Any]:
    """Parse one ``key=value`` override.

    Parameters
    ----------
    text : str
        ``"section.name=value"``; the value is read as a TOML value, else as a string.

    Returns
    -------
    key, value : str, object
    """
    if "=" not in text:
        raise ParameterError(text, None, "override must look like key=value")
    key, raw = text.split("=", 1)
    key, raw = key.strip(), raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    except (RecursionError, ValueError):         # nested too deeply, or a number of > 4300 digits
        shown = raw if len(raw) <= 40 else raw[:37] + "..."
        raise ParameterError(key, shown, "is not a value semidamp can read (too long or nested too deeply)") from None
    return key, value


def _apply_overrides(data: dict[str, Any], overrides: Mapping[str, Any] | Iterable[str] | None) -> None:
    if overrides is None:
        return
    items = overrides.items() if isinstance(overrides, Mapping) else map(parse_override, overrides)
    for key, value in items:
        section, _, name = key.partition(".")
        cls = SECTIONS.get(section)
        if cls is None or not name or name not in {f.name for f in fields(cls)}:
            raise ParameterError(key, value, "unknown configuration key")
        table = data.setdefault(section, {})
        if not isinstance(table, dict):              # a file that gives the section a value, not a table
            raise ParameterError(section, table, "must be a table")
        table[name] = value


def section_from_table(section: str, table: Mapping[str, Any]):
    """One validated parameter section (``plant``, ``controller``, …) from its table.

    Parameters
    ----------
    section : str
        The section's name (a key of :data:`~semidamp.params.SECTIONS`).
    table : mapping
        Its keys and values, as in a scenario file.

    Raises
    ------
    ParameterError
        An unknown section or key, or a value outside the key's valid values.
    """
    cls = SECTIONS.get(section)
    if cls is None:
        raise ParameterError(section, table, "unknown configuration section")
    if not isinstance(table, Mapping):
        raise ParameterError(section, table, "must be a table")
    names = {f.name for f in fields(cls)}
    for key, value in table.items():
        if key not in names:
            raise ParameterError(f"{section}.{key}", value, "unknown configuration key")
    table = dict(table)
    if "coefficients" in table and isinstance(table["coefficients"], list):
        table["coefficients"] = tuple(table["coefficients"])
    try:
        return cls(**table)
    except TypeError as exc:  # pragma: no cover - guarded by the key check above
        raise ParameterError(section, table, str(exc)) from None


def scenario_from_dict(data: Mapping[str, Any], *, default_name: str = "custom") -> Scenario:
    """Build and validate a :class:`~semidamp.params.Scenario` from nested tables.

    Unknown sections or keys raise :class:`~semidamp.params.ParameterError`.
    """
    meta = data.get("scenario", {})
    if not isinstance(meta, Mapping):
        raise ParameterError("scenario", meta, "must be a table")
    meta = dict(meta)
    kwargs: dict[str, Any] = {section: section_from_table(section, table)
                              for section, table in data.items() if section != "scenario"}
    for key in meta:
        if key not in ("name", "description", "notes"):
            raise ParameterError(f"scenario.{key}", meta[key], "unknown configuration key")
    return Scenario(name=str(meta.get("name", default_name)),
                    description=str(meta.get("description", "")),
                    notes=str(meta.get("notes", "")), **kwargs)


def load_scenario(name_or_path: str | Path,
                  overrides: Mapping[str, Any] | Iterable[str] | None = None) -> Scenario:
    """Load a built-in scenario by name, or a scenario TOML file by path.

    Parameters
    ----------
    name_or_path : str or Path
        A built-in name (see :func:`list_scenarios`) or a path to a ``.toml`` file.
    overrides : mapping or iterable of str, optional
        ``{"controller.kp2": 50}`` or ``["controller.kp2=50"]``.

    Returns
    -------
    Scenario

    Raises
    ------
    ParameterError
        Unknown scenario, unknown key, or an invalid value (the message names both).
    """
    builtin = _builtin_files()
    text_name = str(name_or_path)
    if text_name in builtin:
        text = builtin[text_name].read_text()
        default_name = text_name
    else:
        path = Path(name_or_path)
        if not path.is_file():
            raise ParameterError("scenario", text_name,
                                 "no such built-in scenario or file (see `semidamp scenarios`)")
        if path.stat().st_size > MAX_FILE_BYTES:
            raise ParameterError("scenario", text_name, f"is {path.stat().st_size} bytes; a scenario file is at "
                                                        f"most {MAX_FILE_BYTES} bytes")
        try:
            text = path.read_bytes().decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ParameterError("scenario", text_name, f"is not UTF-8 text (byte {exc.start}: "
                                                        f"{exc.object[exc.start:exc.start + 1]!r})") from None
        except OSError as exc:
            raise ParameterError("scenario", text_name, f"cannot be read ({exc.strerror or exc})") from None
        default_name = path.stem
    data = _parse_toml(text, text_name)
    _apply_overrides(data, overrides)
    return scenario_from_dict(data, default_name=default_name)
