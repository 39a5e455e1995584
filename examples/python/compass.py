#!/usr/bin/env python3
"""The Compass module (paper 5.4.2) in Python: the algorithm of modules/src/compass.rs, in the
compass slot (1), as a process of a pfnav run (see launch.toml beside this file).

PF: the fall-off of the angular distance from the desired heading (Table 2: 1.0, 0.5, 0.2, 0 at
0°, 45°, 90°, ≥ 135°) once the supervisor has given one; TF: a fixed row by angle from the front
(Table 3: 100, 75, 5, 0, 0 cm). The numbers may be changed in the scenario's `[modules.compass]`
(`pf_fall_off`, `tf_cm`), as for the Rust Compass.
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from pfnav import frames as f  # noqa: E402
from pfnav.node import empty_frame, run_module  # noqa: E402

COMPASS_SLOT = 1
NO_HEADING, STEERING = 0, 1
PI = math.pi
FRAC_PI_4 = math.pi / 4


def rem_euclid(x: float, y: float) -> float:
    """Rust's f64::rem_euclid (`x % y`, made non-negative): C's fmod, as Rust's `%`."""
    r = math.fmod(x, y)
    return r + abs(y) if r < 0.0 else r


def wrap_angle(a: float) -> float:
    """frames::wrap_angle: into [-π, π), in-range angles bit for bit."""
    if not math.isfinite(a) or -PI <= a < PI:
        return a
    wrapped = rem_euclid(a + PI, 2.0 * PI) - PI
    return wrapped - 2.0 * PI if wrapped >= PI else wrapped


class AngularProfile:
    """modules::AngularProfile: values at 0, π/4, π/2, 3π/4, π of an angle's magnitude, linear
    in between."""

    def __init__(self, values, name, low, high):
        values = [float(v) for v in values]
        if len(values) != 5:
            raise ValueError(f"[modules.compass] {name}: 5 values, not {len(values)}")
        for v in values:
            if not (math.isfinite(v) and low <= v <= high):
                raise ValueError(f"[modules.compass] {name}: {v} is not in [{low}, {high}]")
        self.values = values

    def at(self, angle: float) -> float:
        if not math.isfinite(angle):
            return 0.0
        magnitude = min(abs(wrap_angle(angle)), PI)
        position = magnitude / FRAC_PI_4
        segment = min(math.floor(position), 3)
        fraction = min(max(position - segment, 0.0), 1.0)
        a, b = self.values[segment], self.values[segment + 1]
        return a + (b - a) * fraction


class Compass:
    def __init__(self):
        self.configure({})
        self.handled_reset_epoch = None
        self.state = NO_HEADING

    def configure(self, params: dict) -> None:
        """The scenario's `[modules.compass]`: every key optional, unknown ones refused."""
        unknown = set(params) - {"pf_fall_off", "tf_cm"}
        if unknown:
            raise ValueError(f"[modules.compass]: unknown key {sorted(unknown)[0]!r}")
        # CompassConfig::DEFAULT: the paper's Table 2 and Table 3 rows.
        self.pf_fall_off = AngularProfile(
            params.get("pf_fall_off", [1.0, 0.5, 0.2, 0.0, 0.0]), "pf_fall_off", 0.0, 1.0
        )
        self.tf_cm = AngularProfile(
            params.get("tf_cm", [100.0, 75.0, 5.0, 0.0, 0.0]), "tf_cm", 0.0, sys.float_info.max
        )

    def step(self, sensors: f.SensorFrame, control: f.ModuleControlFrame) -> f.PotentialFrame:
        # A reset request is honoured once per epoch (modules::ResetLatch); Compass keeps no
        # state that a reset would change but its state code.
        if control.reset != 0 and self.handled_reset_epoch != control.epoch:
            self.handled_reset_epoch = control.epoch
            self.state = NO_HEADING
        frame = empty_frame(sensors, COMPASS_SLOT)
        n = frame.direction_count
        spacing = 2.0 * PI / n
        self.state = STEERING if control.epoch > 0 else NO_HEADING
        relative = wrap_angle(control.desired_heading_rad - sensors.compass_rad)
        steering = self.state == STEERING and math.isfinite(relative)
        for i in range(n):
            angle = -PI + spacing * i
            pf = self.pf_fall_off.at(angle - relative) if steering else 0.0
            tf = self.tf_cm.at(angle)
            # modules::sanitise: PF in [-1, 1], TF in [0, ∞), NaN to 0.
            frame.pf[i] = 0.0 if math.isnan(pf) else min(max(pf, -1.0), 1.0)
            frame.tf[i] = max(tf, 0.0) if math.isfinite(tf) else 0.0
        frame.state = self.state
        frame.claims_control = 1 if steering else 0
        return frame


if __name__ == "__main__":
    sys.exit(run_module(Compass(), COMPASS_SLOT))
