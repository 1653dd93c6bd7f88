"""The co-simulated systems of `systems/*.toml` (components, connections, parameter sets), read
with the standard library's tomllib: the same files the Rust masters read through the
wmr-system crate, so every master wires and configures a system the same way."""
from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass

from . import paths


def system_path(name: str) -> str:
    """The system file systems/<name>.toml of the project ([`paths.systems_dir`])."""
    return os.path.join(paths.systems_dir(), f"{name}.toml")



class MasterError(ValueError):
    """Bad input to a master (a user's option, a system file, an FMU's refusal): a one-line
    message naming what was wrong."""


@dataclass(frozen=True)
class Component:
    name: str
    fmu: str
    signal_prefix: str = ""


@dataclass(frozen=True)
class Binding:
    component: int
    name: str
    value: object  # int, float, bool or str, as written


def parse_literal(text: str):
    """A command-line value: an integer, a number, true/false, or else the text."""
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    if text in ("true", "false"):
        return text == "true"
    return text


def show(value) -> str:
    """A value as the Rust master shows it in messages."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and math.isfinite(value) and value == int(value) and abs(value) < 1e16:
        return f"{value:.1f}"
    return str(value)


class System:
    def __init__(self, data: dict, origin: str):
        self.origin = origin  # the file it was read from
        try:
            self.name = data["name"]
            self.description = data["description"]
            self.experiment = data["experiment"]
            self.components = [Component(**c) for c in data["component"]]
            self.connections = [(c["from"], c["to"]) for c in data.get("connection", [])]
            self.parameter_sets = {p["name"]: p for p in data.get("parameter_set", [])}
        except (KeyError, TypeError) as e:
            raise MasterError(f"{origin}: not a system description ({e})") from None
        for src, dst in self.connections:
            self.endpoint(src)
            self.endpoint(dst)
        for p in self.parameter_sets.values():
            for key in p["values"]:
                self.endpoint(key)

    @classmethod
    def load(cls, path: str | None = None) -> "System":
        """The system file at `path` (default: the closed loop of section V)."""
        path = path or system_path("wmr_closed_loop")
        try:
            with open(path, "rb") as f:
                return cls(tomllib.load(f), path)
        except (OSError, tomllib.TOMLDecodeError) as e:
            raise MasterError(f"{path}: {e}") from None

    def component_names(self) -> str:
        return ", ".join(c.name for c in self.components)

    def index(self, name: str):
        return next((i for i, c in enumerate(self.components) if c.name == name), None)

    def endpoint(self, key: str):
        """'component.variable' -> (component index, variable name)."""
        comp, dot, var = key.partition(".")
        if not dot or not var:
            raise MasterError(f"{key!r}: expected COMPONENT.VARIABLE")
        i = self.index(comp)
        if i is None:
            raise MasterError(f"{key!r}: no component {comp!r} (components: {self.component_names()})")
        return i, var

    def items(self, set_name: str) -> list:
        """The values of parameter set `set_name` as COMPONENT.NAME=VALUE items (to apply them on
        another system with the same component names, e.g. the bench loop)."""
        if set_name not in self.parameter_sets:
            raise MasterError(f"unknown parameter set {set_name!r} (one of {', '.join(self.parameter_sets)})")
        return [f"{k}={show(v)}" for k, v in self.parameter_sets[set_name]["values"].items()]

    def bindings(self, set_name: str, items=()):
        """The values of parameter set `set_name`, then of the COMPONENT.NAME=VALUE items (a later
        value of the same variable replaces an earlier one in place)."""
        if set_name not in self.parameter_sets:
            raise MasterError(f"unknown parameter set {set_name!r} (one of {', '.join(self.parameter_sets)})")
        out: list[Binding] = []

        def put(b: Binding):
            for j, x in enumerate(out):
                if (x.component, x.name) == (b.component, b.name):
                    out[j] = b
                    return
            out.append(b)

        for key, value in sorted(self.parameter_sets[set_name]["values"].items()):
            i, name = self.endpoint(key)
            put(Binding(i, name, value))
        for item in items:
            key, sep, text = item.partition("=")
            if not sep:
                raise MasterError(f"--set {item!r}: expected {self.component_names()}.NAME=VALUE")
            try:
                i, name = self.endpoint(key)
            except MasterError as e:
                raise MasterError(f"--set {item!r}: {e}") from None
            put(Binding(i, name, parse_literal(text.strip())))
        return out
