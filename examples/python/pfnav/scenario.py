"""A module's parameters from the run's scenario: its `[modules.<name>]` section.

The supervisor passes the scenario as `pfnav run` got it: the name of a built-in scenario (the
pfnav binary compiles in the files of mission/map/scenarios/ that BUILT_IN_SCENARIOS names; a
built-in name wins over a file of that name, as in mission/map/src/scenario.rs) or a file. The
supervisor has loaded and validated it before it started us.

Only the standard library: `python3 -m pfnav.scenario` prints BUILT_IN_SCENARIOS as JSON (the
tests compare it with the Rust list).
"""

import json
import sys
import tomllib
from pathlib import Path

# mission/map/src/scenario.rs: BUILTIN, in its order.
BUILT_IN_SCENARIOS = [
    "corridor",
    "small",
    "loop",
    "dead-ends",
    "rotated-map",
    "slalom",
    "serpentine",
    "t-junctions",
    "campus",
]

SCENARIO_DIR = Path(__file__).resolve().parents[3] / "mission" / "map" / "scenarios"


class ScenarioError(Exception):
    """The scenario cannot be read; the message names the file."""


def scenario_file(spec: str) -> Path:
    """The file of scenario `spec`: a built-in's file in this repository, else `spec`."""
    if spec in BUILT_IN_SCENARIOS:
        return SCENARIO_DIR / f"{spec}.toml"
    return Path(spec)


def load_parameters(spec: str, module: str) -> dict:
    """The scenario's `[modules.<module>]` section ({} when it has none)."""
    path = scenario_file(spec)
    try:
        with open(path, "rb") as file:
            document = tomllib.load(file)
    except OSError as error:
        raise ScenarioError(f"scenario {spec!r}: cannot read {path}: {error.strerror}")
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"scenario {path}: {error}")
    return document.get("modules", {}).get(module, {})


if __name__ == "__main__":
    json.dump(BUILT_IN_SCENARIOS, sys.stdout)
    sys.stdout.write("\n")
