"""A module's name and parameters from the run's scenario, by its slot: a built-in module's
(slots 0-2) are its `[modules.<name>]` section; a module of the user's own (slots 3-31) is the
`[[mission.modules]]` entry with that slot, its parameters that entry's `params` or its
`[modules.<name>]` section (the scenario gives them in one place).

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


def load_document(spec: str) -> dict:
    """The scenario `spec` as TOML."""
    path = scenario_file(spec)
    try:
        with open(path, "rb") as file:
            return tomllib.load(file)
    except OSError as error:
        raise ScenarioError(f"scenario {spec!r}: cannot read {path}: {error.strerror}")
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"scenario {path}: {error}")


def module_parameters(spec: str, slot: int, builtin_names: dict) -> tuple:
    """The name and parameters of the module in `slot` of scenario `spec`: `builtin_names` names
    the built-in slots; another slot is the `[[mission.modules]]` entry that declares it."""
    document = load_document(spec)
    sections = document.get("modules", {})
    if slot in builtin_names:
        name = builtin_names[slot]
        return name, sections.get(name, {})
    for entry in document.get("mission", {}).get("modules", []):
        if entry.get("slot") == slot:
            name = entry["name"]
            return name, entry.get("params", sections.get(name, {}))
    raise ScenarioError(f"scenario {spec!r} declares no module in slot {slot}")


if __name__ == "__main__":
    json.dump(BUILT_IN_SCENARIOS, sys.stdout)
    sys.stdout.write("\n")
