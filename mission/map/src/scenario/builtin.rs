//! The built-in scenarios: the TOML texts embedded in the binary, each with its name and what it
//! tests. [`super::load`] takes a built-in name before a file path.

/// A built-in scenario, embedded in the binary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuiltinScenario {
    /// Its name, as given to `load`.
    pub name: &'static str,
    /// One line saying what it tests.
    pub description: &'static str,
    /// The TOML text.
    pub source: &'static str,
}

pub(super) const BUILTIN: &[BuiltinScenario] = &[
    BuiltinScenario {
        name: "corridor",
        description: "the default: crossroads, a T and dead ends, 11 landmarks, a 23.5 m route \
                      with five turns and obstacles just before three junctions",
        source: include_str!("../../scenarios/corridor.toml"),
    },
    BuiltinScenario {
        name: "small",
        description: "a short L route of 4 m for fast tests",
        source: include_str!("../../scenarios/small.toml"),
    },
    BuiltinScenario {
        name: "loop",
        description: "a loop of corridors; the route is planned to a goal and passes an obstacle",
        source: include_str!("../../scenarios/loop.toml"),
    },
    BuiltinScenario {
        name: "dead-ends",
        description: "a spine with six dead-end branches; obstacles before two junctions tempt \
                      the robot into the wrong branch",
        source: include_str!("../../scenarios/dead-ends.toml"),
    },
    BuiltinScenario {
        name: "rotated-map",
        description: "a zig-zag route whose map directions are 10 degrees off the world's",
        source: include_str!("../../scenarios/rotated-map.toml"),
    },
    BuiltinScenario {
        name: "slalom",
        description: "a 10 m corridor with six obstacles alternately north and south of its \
                      centre line; the robot weaves past them, then turns south",
        source: include_str!("../../scenarios/slalom.toml"),
    },
    BuiltinScenario {
        name: "serpentine",
        description: "a 31 m serpentine of nine 90° turns, left and right in turn, with a block \
                      on the centre line of one leg",
        source: include_str!("../../scenarios/serpentine.toml"),
    },
    BuiltinScenario {
        name: "t-junctions",
        description: "a ladder of T-junctions: the route turns right, left, left, right, at each \
                      T away from an open corridor, past a block before the last T",
        source: include_str!("../../scenarios/t-junctions.toml"),
    },
    BuiltinScenario {
        name: "campus",
        description: "24 landmarks named 0-9 and A-N on a grid of streets and lanes; the route \
                      is planned across it",
        source: include_str!("../../scenarios/campus.toml"),
    },
];

/// Every built-in scenario; the first is the default.
pub fn builtin() -> &'static [BuiltinScenario] {
    BUILTIN
}

/// The built-in scenario called `name`.
pub fn find_builtin(name: &str) -> Option<&'static BuiltinScenario> {
    BUILTIN.iter().find(|scenario| scenario.name == name)
}
