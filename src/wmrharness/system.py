"""The co-simulated systems of `systems/*.toml` (components, connections, parameter sets), as
wmr-cosim reads and checks them (`wmr-cosim --describe`, the wmr-system crate): the studies list
a system's components and parameter sets and apply one system's set to another with these,
and no second reader of the files exists."""
from __future__ import annotations

import os
from dataclasses import dataclass

from . import cosim, paths
from .cosim import MasterError  # noqa: F401 (re-exported)


def system_path(name: str) -> str:
    """The system file systems/<name>.toml of the project ([`paths.systems_dir`])."""
    return os.path.join(paths.systems_dir(), f"{name}.toml")


@dataclass(frozen=True)
class Component:
    name: str
    fmu: str
    signal_prefix: str = ""


class System:
    def __init__(self, described: dict, origin: str):
        self.origin = origin  # the file it was read from
        self.name = described["name"]
        self.description = described["description"]
        self.experiment = described["experiment"]
        self.components = [Component(**c) for c in described["components"]]
        self.connections = [(c["from"], c["to"]) for c in described["connections"]]
        self.parameter_sets = {p["name"]: p for p in described["parameter_sets"]}

    @classmethod
    def load(cls, path: str | None = None) -> "System":
        """The system file at `path` (default: the closed loop of section V)."""
        path = path or system_path("wmr_closed_loop")
        return cls(cosim.describe(path), path)

    def items(self, set_name: str) -> list:
        """The values of parameter set `set_name` as COMPONENT.NAME=VALUE items (to apply them on
        another system with the same component names, e.g. the bench loop)."""
        if set_name not in self.parameter_sets:
            raise MasterError(f"{self.origin}: no parameter set {set_name!r} (one of {', '.join(self.parameter_sets)})")
        return list(self.parameter_sets[set_name]["items"])
