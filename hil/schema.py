"""A small declarative schema for TOML tables, with one-line errors that name the field.

A table's schema is a dict of :class:`Field`; :func:`validate_table` checks a parsed table
against it (unknown keys, types, ranges, choices) and returns the values with defaults filled
in. Every failure raises :class:`ScenarioError` whose message reads
``<file>: [<table>] <key> = <value>: <what is allowed>``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from emulator.errors import ConfigError

MISSING = object()


class ScenarioError(ConfigError):
    """A scenario file or table is not valid; the message is one line."""

    def __init__(self, where: str, message: str) -> None:
        self.where = where
        ValueError.__init__(self, f"{where}: {message}")
        self.argument, self.value, self.allowed = where, None, message


@dataclass(frozen=True)
class Field:
    """One key of a table: its type, default, and what values are allowed."""

    kind: type | tuple[type, ...]
    default: Any = MISSING
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple | None = None
    items: type | None = None
    item_choices: tuple | None = None
    unit: str = ""
    help: str = ""

    def describe(self) -> str:
        kinds = self.kind if isinstance(self.kind, tuple) else (self.kind,)
        names = " or ".join(_type_name(k, self.items) for k in kinds)
        parts = [names]
        if self.choices:
            parts = ["one of " + ", ".join(repr(c) for c in self.choices)]
        if self.item_choices:
            parts.append("items from " + ", ".join(repr(c) for c in self.item_choices))
        unit = f" {self.unit}" if self.unit else ""
        if self.minimum is not None and self.maximum is not None:
            parts.append(f"from {self.minimum} to {self.maximum}{unit}")
        elif self.minimum is not None:
            parts.append(f">= {self.minimum}{unit}")
        elif self.maximum is not None:
            parts.append(f"<= {self.maximum}{unit}")
        return " ".join(parts)


def _type_name(kind: type, items: type | None) -> str:
    if kind is list:
        plural = {int: "integers", float: "numbers", str: "strings", bool: "booleans"}
        return f"a list of {plural.get(items, 'values')}" if items else "a list"
    return {int: "an integer", float: "a number", str: "a string", bool: "true or false",
            dict: "a table"}.get(kind, kind.__name__)


def _matches(kind: type, value: Any) -> bool:
    if kind is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, kind)


def _check_number(field: Field, value: Any) -> bool:
    if field.minimum is not None and value < field.minimum:
        return False
    return not (field.maximum is not None and value > field.maximum)


def check_value(where: str, key: str, field: Field, value: Any) -> Any:
    kinds = field.kind if isinstance(field.kind, tuple) else (field.kind,)
    shown = f"{key} = {value!r}"
    if not any(_matches(k, value) for k in kinds):
        raise ScenarioError(where, f"{shown} has the wrong type: expected {field.describe()}")
    if isinstance(value, list):
        for item in value:
            if field.items is not None and not _matches(field.items, item):
                raise ScenarioError(where, f"{shown}: every item must be "
                                           f"{_type_name(field.items, None)}")
            if field.item_choices is not None and item not in field.item_choices:
                raise ScenarioError(where, f"{shown}: item {item!r} is not allowed: "
                                           f"{field.describe()}")
            if isinstance(item, int | float) and not _check_number(field, item):
                raise ScenarioError(where, f"{shown}: item {item!r} is not allowed: "
                                           f"{field.describe()}")
        return value
    if field.choices is not None and value not in field.choices:
        raise ScenarioError(where, f"{shown} is not allowed: {field.describe()}")
    if isinstance(value, int | float) and not isinstance(value, bool):
        if value != value or value in (float("inf"), float("-inf")):
            raise ScenarioError(where, f"{shown} is not allowed: a finite number")
        if not _check_number(field, value):
            raise ScenarioError(where, f"{shown} is not allowed: {field.describe()}")
    return value


def validate_table(source: str, table_name: str, table: Any,
                   schema: dict[str, Field]) -> dict[str, Any]:
    """Check ``table`` against ``schema``; return it with defaults filled in."""
    where = f"{source}: [{table_name}]" if table_name else source
    if not isinstance(table, dict):
        raise ScenarioError(where, f"expected a table, found {type(table).__name__}")
    unknown = sorted(set(table) - set(schema))
    if unknown:
        raise ScenarioError(where, f"unknown key {unknown[0]!r}: allowed keys are "
                                   + ", ".join(sorted(schema)))
    out: dict[str, Any] = {}
    for key, field in schema.items():
        if key in table:
            out[key] = check_value(where, key, field, table[key])
        elif field.default is MISSING:
            raise ScenarioError(where, f"missing key {key!r} ({field.describe()})")
        else:
            out[key] = field.default
    return out


def schema_markdown(title: str, schema: dict[str, Field]) -> str:
    """The schema of one table as a Markdown table, for the docs."""
    rows = [f"**{title}**", "", "| key | type and allowed values | default | meaning |",
            "| --- | --- | --- | --- |"]
    for key, field in schema.items():
        default = "required" if field.default is MISSING else f"`{field.default!r}`"
        rows.append(f"| `{key}` | {field.describe()} | {default} | {field.help} |")
    return "\n".join(rows)
