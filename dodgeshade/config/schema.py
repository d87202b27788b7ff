"""A small declarative schema for scene configs.

Each `Spec` checks one value and returns it normalised (ints given for floats become floats,
lists of numbers become tuples). A failed check raises `ConfigError` naming the key path, what
was expected and what was found. Unknown keys get a did-you-mean.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from typing import Any

from dodgeshade.errors import ConfigError, describe


class Spec:
    """One config value: its default and how to check it."""

    doc: str = ""

    def check(self, value: Any, key: str, path: str) -> Any:
        raise NotImplementedError

    def default_value(self) -> Any:
        return self.default  # type: ignore[attr-defined]

    def fail(self, key: str, path: str, expected: str, found: Any) -> ConfigError:
        return ConfigError(f"expected {expected}, found {describe(found)}.", path=path, where=f"key {key}")


@dataclass
class Int(Spec):
    default: int
    lo: int
    hi: int
    doc: str = ""

    odd: bool = False  # True: only odd values (a kernel with a centre texel)

    def check(self, value, key, path):
        expected = f"an {'odd ' if self.odd else ''}integer from {self.lo} to {self.hi}"
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, path, expected, value)
        if not self.lo <= value <= self.hi or (self.odd and value % 2 == 0):
            raise self.fail(key, path, expected, value)
        return value


@dataclass
class Float(Spec):
    default: float
    lo: float
    hi: float
    doc: str = ""
    lo_open: bool = False  # True: the value must be strictly greater than lo
    # > 0: values between 0 and this are refused (0 itself means "none", tinier ones vanish in float32)
    min_positive: float = 0.0

    def _range(self) -> str:
        left = "greater than" if self.lo_open else "at least"
        text = f"a finite number {left} {self.lo:g} and at most {self.hi:g}"
        return text + (f", and 0 or at least {self.min_positive:g}" if self.min_positive else "")

    def check(self, value, key, path):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, path, self._range(), value)
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(key, path, self._range() + " (NaN and infinity are refused)", value)
        too_low = value <= self.lo if self.lo_open else value < self.lo
        if too_low or value > self.hi or 0.0 < value < self.min_positive:
            raise self.fail(key, path, self._range(), value)
        return value


@dataclass
class Bool(Spec):
    default: bool
    doc: str = ""

    def check(self, value, key, path):
        if not isinstance(value, bool):
            raise self.fail(key, path, "true or false", value)
        return value


@dataclass
class Str(Spec):
    default: str
    doc: str = ""
    max_len: int = 1 << 20
    min_len: int = 0  # 1: an empty string is refused (a path, a name)

    def check(self, value, key, path):
        if not isinstance(value, str):
            raise self.fail(key, path, "a string", value)
        if len(value) < self.min_len:
            raise self.fail(key, path, "a string that is not empty", value)
        if len(value) > self.max_len:
            raise self.fail(key, path, f"a string of at most {self.max_len} characters", f"{len(value)} characters")
        return value


@dataclass
class Choice(Spec):
    default: str
    options: tuple[str, ...]
    doc: str = ""

    def check(self, value, key, path):
        options = ", ".join(f'"{o}"' for o in self.options)
        if not isinstance(value, str) or value not in self.options:
            hint = ""
            if isinstance(value, str):
                close = difflib.get_close_matches(value, self.options, n=1)
                if close:
                    hint = f' Did you mean "{close[0]}"?'
            raise ConfigError(
                f"expected one of {options}, found {describe(value)}.{hint}", path=path, where=f"key {key}"
            )
        return value


@dataclass
class ChoiceList(Spec):
    """A list of distinct names, each one of `options` (e.g. which object kinds cast shadows)."""

    default: tuple[str, ...]
    options: tuple[str, ...]
    doc: str = ""

    def check(self, value, key, path):
        options = ", ".join(f'"{o}"' for o in self.options)
        expected = f"a list of distinct names, each one of {options}"
        if not isinstance(value, list):
            raise self.fail(key, path, expected, value)
        for item in value:
            if not isinstance(item, str) or item not in self.options:
                hint = ""
                if isinstance(item, str):
                    close = difflib.get_close_matches(item, self.options, n=1)
                    hint = f' Did you mean "{close[0]}"?' if close else ""
                raise ConfigError(
                    f"expected {expected}, found {describe(item)} in the list.{hint}", path=path, where=f"key {key}"
                )
        if len(set(value)) != len(value):
            twice = next(item for item in value if value.count(item) > 1)
            raise ConfigError(f'expected {expected}, found "{twice}" twice.', path=path, where=f"key {key}")
        return tuple(value)


@dataclass
class Vec(Spec):
    """A fixed-length list of finite numbers, e.g. a colour or an attenuation triple."""

    default: tuple[float, ...]
    lo: float
    hi: float
    doc: str = ""

    def check(self, value, key, path):
        n = len(self.default)
        expected = f"a list of {n} finite numbers, each from {self.lo:g} to {self.hi:g}"
        if not isinstance(value, list) or len(value) != n:
            raise self.fail(key, path, expected, value)
        out = []
        for item in value:
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise self.fail(key, path, expected, value)
            item = float(item)
            if not math.isfinite(item) or not self.lo <= item <= self.hi:
                raise self.fail(key, path, expected, value)
            out.append(item)
        return tuple(out)


@dataclass
class Table(Spec):
    """A TOML table with a fixed set of keys; missing keys take their defaults."""

    fields: dict[str, Spec]
    doc: str = ""
    required: tuple[str, ...] = ()  # keys that have no default: the table must give them

    def default_value(self):
        return {name: spec.default_value() for name, spec in self.fields.items()}

    def check(self, value, key, path):
        if not isinstance(value, dict):
            raise self.fail(key, path, "a table", value)
        for name in value:
            if name not in self.fields:
                raise unknown_key(name, self.fields, join_key(key, name), path)
        for name in self.required:
            if name not in value:
                needed = " and ".join(f'"{n}"' for n in self.required)
                raise ConfigError(f'"{name}" is missing; this table needs {needed}.', path=path, where=f"key {key}")
        out = {}
        for name, spec in self.fields.items():
            sub = join_key(key, name)
            if name in value:
                out[name] = spec.check(value[name], sub, path)
            else:
                out[name] = spec.default_value()
        return out


@dataclass
class TableList(Spec):
    """A TOML array of tables (``[[name]]``), each checked against `item`."""

    item: Table
    max_len: int
    doc: str = ""
    default: list = field(default_factory=list)

    def default_value(self):
        return []

    def check(self, value, key, path):
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.fail(key, path, f"an array of tables ([[{key}]] sections)", value)
        if len(value) > self.max_len:
            raise ConfigError(
                f"at most {self.max_len} [[{key}]] tables are allowed (a limit that keeps a config from "
                f"exhausting the machine), found {len(value)}.",
                path=path,
                where=f"key {key}",
            )
        return [self.item.check(v, f"{key}[{i + 1}]", path) for i, v in enumerate(value)]


@dataclass
class TableMap(Spec):
    """A table of named sub-tables with the same shape (e.g. ``[materials.wall]``)."""

    item: Table
    defaults: dict[str, dict]
    max_len: int = 64
    doc: str = ""

    def default_value(self):
        return {name: self.item.check(v, name, "<defaults>") for name, v in self.defaults.items()}

    def check(self, value, key, path):
        if not isinstance(value, dict):
            raise self.fail(key, path, "a table of named tables", value)
        if len(value) > self.max_len:
            raise ConfigError(
                f"at most {self.max_len} entries are allowed, found {len(value)}.", path=path, where=f"key {key}"
            )
        out = self.default_value()
        for name, sub in value.items():
            base = dict(self.defaults.get(name, {}))
            if isinstance(sub, dict):
                base.update(sub)
                out[name] = self.item.check(base, join_key(key, name), path)
            else:
                out[name] = self.item.check(sub, join_key(key, name), path)
        return out


def join_key(key: str, name: str) -> str:
    return f"{key}.{name}" if key else name


def unknown_key(name: str, known, full_key: str, path: str) -> ConfigError:
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    hint = f' Did you mean "{close[0]}"?' if close else ""
    options = ", ".join(sorted(known))
    return ConfigError(f'unknown key "{name}" (known keys here: {options}).{hint}', path=path, where=f"key {full_key}")


@dataclass
class Optional(Spec):
    """A value that may be left out; None then means "take the default from elsewhere"."""

    inner: Spec
    doc: str = ""
    default: Any = None

    def default_value(self):
        return None

    def check(self, value, key, path):
        return self.inner.check(value, key, path)


@dataclass
class Cell(Spec):
    """A map cell given as [row, column], both counted from 1 as in an editor."""

    doc: str = ""
    default: Any = None

    def check(self, value, key, path):
        expected = "[row, column], two integers counted from 1"
        if (
            not isinstance(value, list)
            or len(value) != 2
            or any(isinstance(v, bool) or not isinstance(v, int) or v < 1 for v in value)
        ):
            raise self.fail(key, path, expected, value)
        return (value[0], value[1])


def _describe(spec: Spec) -> tuple[str, str]:
    """(default, allowed values) of a leaf spec, for the key table."""
    if isinstance(spec, Optional):
        _, allowed = _describe(spec.inner)
        return "(from [enemies])", allowed
    if isinstance(spec, Int):
        return str(spec.default), f"{spec.lo} .. {spec.hi}" + (", odd" if spec.odd else "")
    if isinstance(spec, Float):
        left = "(" if spec.lo_open else "["
        if spec.min_positive:
            return f"{spec.default:g}", f"0 or [{spec.min_positive:g}, {spec.hi:g}]"
        return f"{spec.default:g}", f"{left}{spec.lo:g}, {spec.hi:g}]"
    if isinstance(spec, Bool):
        return str(spec.default).lower(), "true, false"
    if isinstance(spec, Choice):
        return f'"{spec.default}"', ", ".join(spec.options)
    if isinstance(spec, ChoiceList):
        return "[" + ", ".join(f'"{v}"' for v in spec.default) + "]", "a list of: " + ", ".join(spec.options)
    if isinstance(spec, Vec):
        return "[" + ", ".join(
            f"{v:g}" for v in spec.default
        ) + "]", f"{len(spec.default)} numbers in [{spec.lo:g}, {spec.hi:g}]"
    if isinstance(spec, Cell):
        return "next E cell", "[row, column], from 1"
    if isinstance(spec, Str):
        return (f'"{spec.default}"' if "\n" not in spec.default else "..."), "text"
    return "", ""


def key_table(table: Table) -> list[str]:
    """Markdown rows describing every key of `table` (docs/config.md carries them; a test keeps them in step)."""
    rows = ["| key | default | allowed | meaning |", "|---|---|---|---|"]

    def walk(spec: Spec, key: str):
        if isinstance(spec, Table):
            for name, sub in spec.fields.items():
                walk(sub, join_key(key, name))
        elif isinstance(spec, TableList):
            for name, sub in spec.item.fields.items():
                walk(sub, f"{key}[N].{name}")
        elif isinstance(spec, TableMap):
            for name, sub in spec.item.fields.items():
                walk(sub, f"{key}.NAME.{name}")
        else:
            default, allowed = _describe(spec)
            doc = spec.doc or getattr(getattr(spec, "inner", None), "doc", "")
            rows.append(f"| `{key}` | {default} | {allowed} | {doc} |")

    walk(table, "")
    return rows
