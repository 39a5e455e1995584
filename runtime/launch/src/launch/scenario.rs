//! A launch for a run of a scenario: the scenario says which modules run (`[[mission.modules]]`),
//! the launch description how; [`Launch::for_scenario`] fills in a process for each module the
//! description does not play and refuses what cannot run.

use super::{Launch, LaunchError, Location, MOVING_STATES, ProcessSpec};
use crate::role::Role;
use frames::ModuleId;
use map::params::ModuleSets;

impl Launch {
    /// This launch for a run of a scenario whose modules are `sets`: the scenario says which
    /// modules run, the launch how. Every module the scenario declares that no process plays
    /// gets one, Compass and MapNavi as much as a module of the user's own (`pfnav node module
    /// --slot N`, named after the module, at the priority of the launch's first module process,
    /// the default staleness policy: 2 ticks, dropped); Avoid never lacks one, since
    /// [`Launch::load`] refuses a launch without its fail-safe entry. A built-in module's
    /// process whose module the scenario does not declare (Compass, say) is left out. Refused,
    /// with the entry's line: a `role = "module"` process for a slot the scenario does not
    /// declare, a name already taken, Avoid not active in a state in which the robot moves, or
    /// an external module (`external = true`, a program of its own) that no process with a
    /// `command` plays: no registry builds it, so nothing else could start it.
    pub fn for_scenario(&self, sets: &ModuleSets) -> Result<Self, LaunchError> {
        let refuse = |index: Option<usize>, name: &str, problem: String| LaunchError::Invalid {
            location: Location {
                file: self.origin.clone(),
                line: index.and_then(|i| self.lines.get(i).copied().flatten()),
            },
            name: name.to_owned(),
            problem,
        };
        for state in MOVING_STATES {
            if !sets.active[state.index()].contains(ModuleId::AVOID) {
                return Err(LaunchError::Missing {
                    location: Location {
                        file: self.origin.clone(),
                        line: None,
                    },
                    problem: format!(
                        "Avoid is the fail-safe module, but the scenario's mission state {:?} (in \
                         which the robot moves) does not take it",
                        state.name()
                    ),
                });
            }
        }
        // An external module is a program of its own: only a `command` can start it.
        for decl in sets.modules.iter().filter(|d| d.external) {
            let i = (self.process.iter()).position(|p| self.slot(p) == Some(decl.slot.0));
            if i.is_none_or(|i| self.process[i].command.is_empty()) {
                let name = i.map_or(&decl.name, |i| &self.process[i].name);
                let (module, slot) = (&decl.name, decl.slot.0);
                return Err(refuse(
                    i,
                    name,
                    format!(
                        "the scenario's module {module:?} (slot {slot}) is external, a program of its \
                     own: it needs a process with its `command` (role = \"module\", module = \
                     {slot}, command = [...]) in a launch description (--launch)"
                    ),
                ));
            }
        }
        let mut launch = self.clone();
        let mut kept = Vec::new();
        let mut lines = Vec::new();
        for (i, p) in self.process.iter().enumerate() {
            match self.slot(p) {
                Some(slot) if sets.by_slot(ModuleId(slot)).is_none() => {
                    if p.role == Role::Module {
                        return Err(refuse(
                            Some(i),
                            &p.name,
                            format!(
                                "module slot {slot}: the scenario declares no module in it \
                                 ([[mission.modules]]), so no mission state would ever take it"
                            ),
                        ));
                    }
                }
                _ => {
                    kept.push(p.clone());
                    lines.push(self.lines.get(i).copied().flatten());
                }
            }
        }
        let priority = kept
            .iter()
            .find(|p| self.slot(p).is_some())
            .map_or(0, |p| p.priority);
        // Before the composer, as the built-in launch starts its modules.
        let at = kept
            .iter()
            .position(|p| p.role == Role::Composer)
            .unwrap_or(kept.len());
        let mut added = Vec::new();
        for decl in &sets.modules {
            if kept.iter().any(|p| self.slot(p) == Some(decl.slot.0)) {
                continue;
            }
            if let Some(i) = self.process.iter().position(|p| p.name == decl.name) {
                return Err(refuse(
                    Some(i),
                    &decl.name,
                    format!(
                        "the scenario's module {:?} (slot {}) needs a process of that name, but \
                         this one plays another part: give the module's process here \
                         (role = \"module\", module = {})",
                        decl.name, decl.slot.0, decl.slot.0
                    ),
                ));
            }
            let mut spec = ProcessSpec::new(&decl.name, Role::Module);
            spec.module = Some(decl.slot.0);
            spec.priority = priority;
            added.push(spec);
        }
        let count = added.len();
        kept.splice(at..at, added);
        lines.splice(at..at, std::iter::repeat_n(None, count));
        launch.process = kept;
        launch.lines = lines;
        Ok(launch)
    }
}
