"""The hook for extra effects (the diagnosis builds its candidate effects on it).

An Effect is any object with some of these methods; the Plant calls those that exist:

    configure(plant, channel_configs)   # on (re)build: edit the per-channel PlantConfig copies in place
                                        # (parameter overrides: tube, valve, chamber, finger, material, ...)
    command(plant, dt, valves, pump, exhaust) -> (valves, pump, exhaust)
                                        # before each step: alter what the plant receives (numpy bool arrays)
    state(plant, dt)                    # after each step: read or edit plant.state (channel and global
                                        # state arrays, see layout.py: S[:, S_M] chamber air mass, ...)
    output(plant, out) -> PlantOutput   # last: alter what the sensors report

Effects run in the order they were added. `plant.add_effect(e)`, `plant.remove_effect(e)`;
`plant.rebuild()` re-runs `configure` after an effect changed its parameters.
Built-in faults (plant.inject_fault) use the same mechanism; see faults.py.
With effects that have `command` or `state`, `replay` steps one step at a time (still in the C kernel).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field


@dataclass
class Override:
    """A parameter override as an effect: set config path (e.g. "tube.length") to value (SI units) on some channels."""
    path: str
    value: object
    channels: tuple = ()          # 1-based channel numbers; empty = all
    name: str = field(default="override")

    def configure(self, plant, channel_configs):
        """Sets the override on the per-channel config copies of the channels it names (all when empty)."""
        for i, cfg in enumerate(channel_configs, start=1):
            if self.channels and i not in self.channels:
                continue
            set_path(cfg, self.path, self.value)


def set_path(cfg, path: str, value) -> None:
    """Sets a dotted attribute path on a PlantConfig ("valve.conductance", "finger.width", "material.c10") to value, SI
    units.
    """
    parts = path.split(".")
    obj = cfg
    for part in parts[:-1]:
        obj = getattr(obj, part)
    last = parts[-1]
    if isinstance(obj, dict):
        obj[last] = value
        return
    if not hasattr(obj, last):
        raise ValueError(f"unknown plant parameter {path!r}")
    try:
        setattr(obj, last, value)
    except dataclasses.FrozenInstanceError:  # frozen geometry: replace it on its parent
        parent = cfg
        for part in parts[:-2]:
            parent = getattr(parent, part)
        setattr(parent, parts[-2], dataclasses.replace(obj, **{last: value}))
