//! The composer's per-tick state, shared by the composer process and the in-process engine: the
//! latest frame of each module, staleness judged by tick (and, in real time, by timestamp), the
//! active set in force, and the fail-safe rule.
//!
//! Pure and allocation-free: the caller passes the tick and, in real time, the clock reading.

use crate::compose::{Composition, ModuleInput, compose};
use crate::config::ComposerConfig;
use frames::{
    ActiveSetFrame, DirectionGrid, FrameHeader, MAX_MODULES, ModuleMask, MotorCommand,
    PotentialFrame, Tick, TickPeriod,
};

/// What the composer does when an active module's frame is missing or too old.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OnStale {
    /// Compose without it.
    Drop,
    /// Forbid forward motion (turning on the spot stays allowed): the module is a safety one.
    Stop,
}

/// A module's staleness policy, from the launch description.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StalenessPolicy {
    /// A frame answering tick t still counts at tick t + `max_age_ticks`.
    pub max_age_ticks: u64,
    /// What happens past that.
    pub on_stale: OnStale,
}

impl StalenessPolicy {
    /// Drop after `max_age_ticks`.
    pub const fn drop_after(max_age_ticks: u64) -> Self {
        Self {
            max_age_ticks,
            on_stale: OnStale::Drop,
        }
    }

    /// Stop forward motion after `max_age_ticks`.
    pub const fn stop_after(max_age_ticks: u64) -> Self {
        Self {
            max_age_ticks,
            on_stale: OnStale::Stop,
        }
    }
}

/// The policies of the built-in modules: Avoid fails safe, Compass and MapNavi are dropped. Two
/// ticks of age are tolerated (a frame one tick late is normal in real time).
pub const DEFAULT_POLICIES: [StalenessPolicy; MAX_MODULES] = {
    let mut policies = [StalenessPolicy::drop_after(2); MAX_MODULES];
    policies[0] = StalenessPolicy::stop_after(2);
    policies
};

/// How many active sets can wait for their effective tick at once.
const PENDING_SETS: usize = 4;

/// Counters the composer reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TickCounters {
    /// Ticks composed.
    pub ticks: u64,
    /// Frames refused because they came from an older generation than one already seen.
    pub old_generation_frames: u64,
    /// Ticks where some active module was stale.
    pub stale_ticks: u64,
    /// Ticks where forward motion was forbidden by a fail-safe module being stale.
    pub fail_safe_ticks: u64,
}

/// The latest frame per module and the active set; composes one tick at a time.
#[derive(Clone, Debug)]
pub struct TickComposer {
    config: ComposerConfig,
    grid: DirectionGrid,
    policies: [StalenessPolicy; MAX_MODULES],
    /// The modules of the launch: a fail-safe one among them stops forward motion when stale,
    /// whether it is in the active set or not.
    present: ModuleMask,
    latest: [Option<PotentialFrame>; MAX_MODULES],
    generation: [u32; MAX_MODULES],
    active: ActiveSetFrame,
    /// Sets received but not yet in force, oldest epoch first.
    pending: [Option<ActiveSetFrame>; PENDING_SETS],
    composition: Composition,
    sequence: u64,
    counters: TickCounters,
    tick: TickPeriod,
}

impl TickComposer {
    /// A composer with no frame and no active module yet.
    pub fn new(
        config: ComposerConfig,
        grid: DirectionGrid,
        policies: [StalenessPolicy; MAX_MODULES],
    ) -> Self {
        Self {
            config,
            grid,
            policies,
            present: ModuleMask::of(&frames::ModuleId::BUILT_IN),
            latest: [None; MAX_MODULES],
            generation: [0; MAX_MODULES],
            active: ActiveSetFrame::default(),
            pending: [None; PENDING_SETS],
            composition: Composition::new(),
            sequence: 0,
            counters: TickCounters::default(),
            tick: TickPeriod::DEFAULT,
        }
    }

    /// Sets the run's tick period ([`TickPeriod::DEFAULT`] unless set): a frame is stale in
    /// time once older than its policy's ticks of it.
    pub fn set_tick_period(&mut self, tick: TickPeriod) {
        self.tick = tick;
    }

    /// The run's tick period.
    pub fn tick_period(&self) -> TickPeriod {
        self.tick
    }

    /// Sets the modules of the launch (the three built-in ones by default).
    pub fn set_present(&mut self, present: ModuleMask) {
        self.present = present;
    }

    /// Keeps `frame` as its module's latest, unless it comes from an older generation than a
    /// frame already kept (a dead writer's frame never mixes into a tick after its restart) or
    /// is older than the one kept. Returns whether it was kept.
    pub fn offer(&mut self, frame: &PotentialFrame) -> bool {
        let slot = frame.module.index();
        if slot >= MAX_MODULES {
            return false;
        }
        let generation = frame.header.generation;
        if generation < self.generation[slot] {
            self.counters.old_generation_frames += 1;
            return false;
        }
        if generation > self.generation[slot] {
            self.generation[slot] = generation;
        } else if let Some(kept) = &self.latest[slot]
            && kept.header.tick > frame.header.tick
        {
            return false;
        }
        self.latest[slot] = Some(*frame);
        true
    }

    /// Takes a new active set; one whose `effective_tick` lies ahead waits until that tick (the
    /// set in force until then stays). A set not newer than the newest known is ignored; newer
    /// means a higher epoch, or the same epoch with more events handled.
    pub fn offer_active_set(&mut self, set: &ActiveSetFrame) {
        let newest = self
            .pending
            .iter()
            .rev()
            .flatten()
            .next()
            .unwrap_or(&self.active);
        let is_newer = (set.epoch, set.events_handled) > (newest.epoch, newest.events_handled);
        if !is_newer {
            return;
        }
        if let Some(free) = self.pending.iter_mut().find(|p| p.is_none()) {
            *free = Some(*set);
        } else {
            // Full: the oldest pending set is superseded anyway; keep the order.
            self.pending.rotate_left(1);
            self.pending[PENDING_SETS - 1] = Some(*set);
        }
    }

    /// Puts in force the newest pending set whose effective tick has come; drops older ones.
    fn promote(&mut self, tick: Tick) {
        let Some(last_due) = self
            .pending
            .iter()
            .rposition(|p| p.is_some_and(|set| set.effective_tick <= tick))
        else {
            return;
        };
        self.active = self.pending[last_due].expect("found above");
        self.pending.rotate_left(last_due + 1);
        for slot in &mut self.pending[PENDING_SETS - last_due - 1..] {
            *slot = None;
        }
    }

    /// The active set in force.
    pub fn active_set(&self) -> &ActiveSetFrame {
        &self.active
    }

    /// The set that will be in force at `tick`: the newest pending one due by then, else the
    /// one in force now.
    fn set_at(&self, tick: Tick) -> &ActiveSetFrame {
        self.pending
            .iter()
            .rev()
            .flatten()
            .find(|set| set.effective_tick <= tick)
            .unwrap_or(&self.active)
    }

    /// Whether every module that is present and active at `tick` has answered it, so that
    /// `tick` can be composed before its deadline. False when no module is: there is no answer to
    /// wait for, and composing early would run ahead of the sensors, tick after tick.
    pub fn answered_all(&self, tick: Tick) -> bool {
        let awaited = self.awaited(tick);
        !awaited.is_empty() && self.unanswered(tick, awaited).is_empty()
    }

    /// The modules whose answers `tick` waits for: present and active at `tick`.
    pub fn awaited(&self, tick: Tick) -> ModuleMask {
        ModuleMask(self.present.0 & self.set_at(tick).modules.0)
    }

    /// The modules of `among` awaited at `tick` whose kept frame does not answer it yet. Costs
    /// the members of `among`, not every slot: a waiting loop asks about the modules it has just
    /// heard from and keeps the rest of its answer.
    pub fn unanswered(&self, tick: Tick, among: ModuleMask) -> ModuleMask {
        let mut unanswered = ModuleMask::EMPTY;
        for module in ModuleMask(among.0 & self.awaited(tick).0).iter() {
            let answers = self
                .latest(module.index())
                .is_some_and(|frame| frame.header.tick >= tick);
            if !answers {
                unanswered = unanswered.with(module);
            }
        }
        unanswered
    }

    /// The latest frame kept for `slot`, if any.
    pub fn latest(&self, slot: usize) -> Option<&PotentialFrame> {
        self.latest.get(slot).and_then(Option::as_ref)
    }

    /// Composes `tick` from the latest frames of the active modules. `now_ns` is the clock in
    /// real time (frames older than their policy's age in time are stale too); `None` in lockstep,
    /// where only ticks count.
    pub fn compose(&mut self, tick: Tick, now_ns: Option<u64>) -> MotorCommand {
        self.promote(tick);
        let active = self.active.modules;
        let mut stale = ModuleMask::EMPTY;
        let mut fail_safe = false;
        let mut fresh = ModuleMask::EMPTY;
        for module in ModuleMask(active.0 | self.present.0).iter() {
            let slot = module.index();
            let policy = self.policies[slot];
            let is_fresh = self.latest[slot]
                .as_ref()
                .is_some_and(|frame| is_fresh(&frame.header, tick, now_ns, policy, self.tick));
            let is_active = active.contains(module);
            if is_fresh && is_active {
                fresh = fresh.with(module);
            } else if !is_fresh {
                if is_active {
                    stale = stale.with(module);
                }
                // A fail-safe module guards the robot whether it takes part or not.
                fail_safe |= policy.on_stale == OnStale::Stop && self.present.contains(module);
            }
        }
        let gains = self.active.gains;
        let latest = &self.latest;
        let inputs = fresh.iter().filter_map(|module| {
            latest[module.index()]
                .as_ref()
                .map(|frame| ModuleInput::from_frame(frame, gains[module.index()]))
        });
        compose(&self.config, self.grid, inputs, &mut self.composition);

        let mut command = MotorCommand {
            header: FrameHeader {
                tick,
                sequence: self.sequence,
                ..FrameHeader::default()
            },
            ..MotorCommand::default()
        };
        self.composition.steering().write_to(&mut command);
        command.stale = stale;
        command.active_epoch = self.active.epoch;
        if fail_safe {
            command.v_cm_s = 0.0;
            command.fail_safe = 1;
            self.counters.fail_safe_ticks += 1;
        }
        if self.active.finished != 0 {
            command.v_cm_s = 0.0;
            command.omega_rad_s = 0.0;
        }
        if !stale.is_empty() {
            self.counters.stale_ticks += 1;
        }
        self.sequence += 1;
        self.counters.ticks += 1;
        command
    }

    /// Every stage of the last composition.
    pub fn composition(&self) -> &Composition {
        &self.composition
    }

    /// Counters so far.
    pub fn counters(&self) -> TickCounters {
        self.counters
    }
}

fn is_fresh(
    header: &FrameHeader,
    tick: Tick,
    now_ns: Option<u64>,
    policy: StalenessPolicy,
    period: TickPeriod,
) -> bool {
    let young_in_ticks = header.tick <= tick && tick - header.tick <= policy.max_age_ticks;
    let young_in_time = now_ns.is_none_or(|now| {
        now.saturating_sub(header.stamp_ns) <= period.stamp_ns(policy.max_age_ticks + 1)
    });
    young_in_ticks && young_in_time
}

#[cfg(test)]
mod tests {
    use super::*;
    use frames::ModuleId;

    fn grid() -> DirectionGrid {
        DirectionGrid::paper()
    }

    /// A frame that wants straight ahead with a generous TF.
    fn ahead(module: ModuleId, tick: Tick, generation: u32) -> PotentialFrame {
        let mut frame = PotentialFrame::empty(module, grid());
        frame.header.tick = tick;
        frame.header.generation = generation;
        frame.pf_mut()[grid().front()] = 1.0;
        frame.tf_mut().fill(100.0);
        frame
    }

    fn active(modules: &[ModuleId], epoch: u64, effective_tick: Tick) -> ActiveSetFrame {
        ActiveSetFrame {
            modules: ModuleMask::of(modules),
            gains: [1.0; MAX_MODULES],
            epoch,
            effective_tick,
            ..ActiveSetFrame::default()
        }
    }

    fn composer() -> TickComposer {
        TickComposer::new(ComposerConfig::DEFAULT, grid(), DEFAULT_POLICIES)
    }

    #[test]
    fn composer_drives_forward_on_fresh_frames_of_the_active_modules() {
        let mut c = composer();
        c.offer_active_set(&active(&[ModuleId::AVOID, ModuleId::COMPASS], 1, 0));
        c.offer(&ahead(ModuleId::AVOID, 5, 0));
        c.offer(&ahead(ModuleId::COMPASS, 5, 0));
        let command = c.compose(5, None);
        assert!(command.v_cm_s > 0.0);
        assert_eq!(
            command.composed,
            ModuleMask::of(&[ModuleId::AVOID, ModuleId::COMPASS])
        );
        assert!(command.stale.is_empty());
        assert_eq!(command.active_epoch, 1);
    }

    #[test]
    fn composer_drops_frames_older_than_their_staleness_limit() {
        let mut c = composer();
        c.offer_active_set(&active(&[ModuleId::AVOID, ModuleId::COMPASS], 1, 0));
        c.offer(&ahead(ModuleId::AVOID, 10, 0));
        c.offer(&ahead(ModuleId::COMPASS, 7, 0));
        let command = c.compose(10, None);
        assert_eq!(command.composed, ModuleMask::of(&[ModuleId::AVOID]));
        assert_eq!(command.stale, ModuleMask::of(&[ModuleId::COMPASS]));
        assert_eq!(command.fail_safe, 0);
        assert!(command.v_cm_s > 0.0);
    }

    #[test]
    fn a_stale_avoid_frame_forbids_forward_motion() {
        let mut c = composer();
        c.offer_active_set(&active(&[ModuleId::AVOID, ModuleId::COMPASS], 1, 0));
        c.offer(&ahead(ModuleId::AVOID, 1, 0));
        c.offer(&ahead(ModuleId::COMPASS, 10, 0));
        let command = c.compose(10, None);
        assert_eq!(command.v_cm_s, 0.0);
        assert_eq!(command.fail_safe, 1);
        assert_eq!(c.counters().fail_safe_ticks, 1);
    }

    #[test]
    fn a_missing_avoid_frame_forbids_forward_motion() {
        let mut c = composer();
        c.offer_active_set(&active(&[ModuleId::AVOID, ModuleId::COMPASS], 1, 0));
        c.offer(&ahead(ModuleId::COMPASS, 0, 0));
        let command = c.compose(0, None);
        assert_eq!(command.v_cm_s, 0.0);
        assert_eq!(command.fail_safe, 1);
    }

    #[test]
    fn frames_are_stale_by_timestamp_in_real_time() {
        let mut c = composer();
        c.offer_active_set(&active(&[ModuleId::COMPASS], 1, 0));
        let mut frame = ahead(ModuleId::COMPASS, 3, 0);
        frame.header.stamp_ns = 1_000_000_000;
        c.offer(&frame);
        let period = TickPeriod::DEFAULT.ns();
        let young = c.compose(3, Some(1_000_000_000 + period));
        assert!(young.stale.is_empty());
        let old = c.compose(3, Some(1_000_000_000 + 10 * period));
        assert_eq!(old.stale, ModuleMask::of(&[ModuleId::COMPASS]));

        // At a 1 ms period the same frame is stale 10 ms later, young 1 ms later.
        let mut fast = composer();
        fast.set_tick_period(TickPeriod::from_ms(1).unwrap());
        fast.offer_active_set(&active(&[ModuleId::COMPASS], 1, 0));
        fast.offer(&frame);
        assert!(fast.compose(3, Some(1_001_000_000)).stale.is_empty());
        let late = fast.compose(3, Some(1_010_000_000));
        assert_eq!(late.stale, ModuleMask::of(&[ModuleId::COMPASS]));
    }

    #[test]
    fn a_dead_generations_frame_never_mixes_in_after_a_restart() {
        let mut c = composer();
        assert!(c.offer(&ahead(ModuleId::AVOID, 20, 1)));
        assert!(!c.offer(&ahead(ModuleId::AVOID, 21, 0)));
        assert_eq!(c.latest(0).unwrap().header.generation, 1);
        assert_eq!(c.counters().old_generation_frames, 1);
        // A new generation is accepted even if it answers an older tick than the last kept.
        assert!(c.offer(&ahead(ModuleId::AVOID, 19, 2)));
    }

    #[test]
    fn a_tick_is_answered_once_every_active_module_has_answered_it() {
        let mut c = composer();
        c.offer_active_set(&active(&[ModuleId::AVOID, ModuleId::COMPASS], 1, 0));
        c.offer(&ahead(ModuleId::AVOID, 5, 0));
        assert!(!c.answered_all(5), "compass has not answered");
        c.offer(&ahead(ModuleId::COMPASS, 5, 0));
        assert!(c.answered_all(5));
        assert!(!c.answered_all(6), "no frame of tick 6 yet");
        // A set due at tick 6 that adds MapNavi waits for MapNavi's answer too.
        c.offer_active_set(&active(&[ModuleId::AVOID, ModuleId::MAPNAVI], 2, 6));
        c.offer(&ahead(ModuleId::AVOID, 6, 0));
        c.offer(&ahead(ModuleId::COMPASS, 6, 0));
        assert!(
            !c.answered_all(6),
            "mapnavi, active from tick 6, has not answered"
        );
        c.offer(&ahead(ModuleId::MAPNAVI, 6, 0));
        assert!(c.answered_all(6));
    }

    #[test]
    fn unanswered_names_the_awaited_modules_of_those_asked_about_that_have_not_answered() {
        let mut c = composer();
        let slots = [ModuleId(0), ModuleId(3), ModuleId(17)];
        c.set_present(ModuleMask::of(&slots));
        c.offer_active_set(&active(&slots, 1, 0));
        c.offer(&ahead(ModuleId(3), 5, 0));
        assert_eq!(c.awaited(5), ModuleMask::of(&slots));
        let all = ModuleMask(u32::MAX);
        assert_eq!(
            c.unanswered(5, all),
            ModuleMask::of(&[ModuleId(0), ModuleId(17)])
        );
        // Only the modules asked about, and only awaited ones (slot 9 is not present).
        assert_eq!(
            c.unanswered(5, ModuleMask::of(&[ModuleId(3), ModuleId(17), ModuleId(9)])),
            ModuleMask::of(&[ModuleId(17)])
        );
        c.offer(&ahead(ModuleId(0), 5, 0));
        c.offer(&ahead(ModuleId(17), 6, 0));
        assert!(c.unanswered(5, all).is_empty());
        assert!(c.answered_all(5));
    }

    #[test]
    fn with_no_active_module_no_tick_counts_as_answered() {
        // The set in force before any is offered is empty; so is one the mission empties. A
        // composer that took "all of none answered" as true would compose every tick at once.
        let mut c = composer();
        for module in ModuleId::BUILT_IN {
            c.offer(&ahead(module, 3, 0));
        }
        assert!(!c.answered_all(3));
        c.offer_active_set(&active(&[], 1, 0));
        assert!(!c.answered_all(3));
        // An active module that is not present (no process declared for it) is not waited for.
        c.set_present(ModuleMask::of(&[ModuleId::AVOID]));
        c.offer_active_set(&active(&[ModuleId::COMPASS], 2, 0));
        assert!(!c.answered_all(3));
    }

    #[test]
    fn an_active_set_holds_from_its_effective_tick() {
        let mut c = composer();
        c.offer_active_set(&active(&[ModuleId::COMPASS], 1, 0));
        c.offer_active_set(&active(&[ModuleId::MAPNAVI], 2, 8));
        c.offer(&ahead(ModuleId::COMPASS, 7, 0));
        c.offer(&ahead(ModuleId::MAPNAVI, 7, 0));
        assert_eq!(
            c.compose(7, None).composed,
            ModuleMask::of(&[ModuleId::COMPASS])
        );
        c.offer(&ahead(ModuleId::MAPNAVI, 8, 0));
        let at_eight = c.compose(8, None);
        assert_eq!(at_eight.composed, ModuleMask::of(&[ModuleId::MAPNAVI]));
        assert_eq!(at_eight.active_epoch, 2);
        // An older epoch arriving late changes nothing.
        c.offer_active_set(&active(&[ModuleId::COMPASS], 1, 0));
        assert_eq!(c.compose(8, None).active_epoch, 2);
    }

    #[test]
    fn a_stale_avoid_forbids_forward_motion_even_when_it_is_not_active() {
        let mut c = composer();
        c.offer_active_set(&active(&[ModuleId::MAPNAVI], 1, 0));
        c.offer(&ahead(ModuleId::AVOID, 1, 0));
        c.offer(&ahead(ModuleId::MAPNAVI, 10, 0));
        let command = c.compose(10, None);
        assert_eq!(command.v_cm_s, 0.0);
        assert_eq!(command.fail_safe, 1);
        assert!(
            command.stale.is_empty(),
            "only active modules are reported stale"
        );
        c.set_present(ModuleMask::of(&[ModuleId::MAPNAVI]));
        assert!(
            c.compose(10, None).v_cm_s > 0.0,
            "a launch without Avoid is not held back"
        );
    }

    #[test]
    fn a_finished_mission_stops_the_robot() {
        let mut c = composer();
        let mut set = active(&[ModuleId::COMPASS], 1, 0);
        set.finished = 1;
        c.offer_active_set(&set);
        c.offer(&ahead(ModuleId::COMPASS, 0, 0));
        let command = c.compose(0, None);
        assert_eq!((command.v_cm_s, command.omega_rad_s), (0.0, 0.0));
    }
}
