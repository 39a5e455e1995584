#!/usr/bin/env python3
"""A fifth behaviour module, in Python, in a slot of its own (3): "open way". It prefers the
directions ahead that have the most room, as far as its PSDs see: a mild pull toward the open
part of a corridor ahead, never a veto (Avoid forbids; this module only asks).

PF: for a direction θ within 90° of the front, `gain` · cos θ · min(range(θ), reach_cm) /
reach_cm; 0 behind. In a straight corridor that is a bump straight ahead, leaning toward the
side with more room; before a wall it fades, and the open side wins. TF: each direction's free
range (how far it is safe to go there), as the PSD reads it.

The scenario declares it (examples/python/fifth/scenario.toml):

    [[mission.modules]]
    name = "fifth"
    slot = 3
    external = true         # a program of its own: launch.toml gives its command
    [modules.fifth]         # its parameters, every key optional, unknown ones refused
    gain = 0.3              # the bump's height, in (0, 1]
    reach_cm = 80           # a range beyond this counts as fully open, in [1, 1000]

Run it from the repository root after `examples/python/install.sh`:

    pfnav run examples/python/fifth/scenario.toml --lockstep --launch examples/python/fifth/launch.toml
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from pfnav import frames as f  # noqa: E402
from pfnav.node import empty_frame, run_module  # noqa: E402

FIFTH_SLOT = 3
OPEN = 1
PI = math.pi


class OpenWay:
    def __init__(self):
        self.configure({})
        self.state = 0

    def configure(self, params: dict) -> None:
        """The scenario's `[modules.fifth]`: every key optional, unknown ones refused, each number
        within its bound."""
        unknown = set(params) - {"gain", "reach_cm"}
        if unknown:
            raise ValueError(f"[modules.fifth]: unknown key {sorted(unknown)[0]!r}")
        self.gain = self.bounded(params, "gain", 0.3, 0.01, 1.0)
        self.reach_cm = self.bounded(params, "reach_cm", 80.0, 1.0, 1000.0)

    @staticmethod
    def bounded(params: dict, key: str, default: float, low: float, high: float) -> float:
        value = float(params.get(key, default))
        if not (math.isfinite(value) and low <= value <= high):
            raise ValueError(f"[modules.fifth] {key} is {value}: it must be from {low} to {high}")
        return value

    def step(self, sensors: f.SensorFrame, control: f.ModuleControlFrame) -> f.PotentialFrame:
        frame = empty_frame(sensors, FIFTH_SLOT)
        n = frame.direction_count
        spacing = 2.0 * PI / n
        for i in range(n):
            angle = -PI + spacing * i  # the grid's θ_i, clockwise-positive, 0 straight ahead
            free = sensors.ranges_cm[i]
            free = max(free, 0.0) if math.isfinite(free) else 0.0
            ahead = math.cos(angle)
            pf = self.gain * ahead * min(free, self.reach_cm) / self.reach_cm if ahead > 0 else 0.0
            # modules::sanitise: PF in [-1, 1], TF in [0, ∞).
            frame.pf[i] = min(max(pf, 0.0), 1.0)
            frame.tf[i] = free
        self.state = OPEN
        frame.state = self.state
        return frame


if __name__ == "__main__":
    sys.exit(run_module(OpenWay(), FIFTH_SLOT))
