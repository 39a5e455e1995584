//! The composer process. In real time: a 50 ms loop on an absolute-time grid (SCHED_FIFO and
//! locked memory when the launch description asks and the OS allows) which composes tick k with
//! `composer::TickComposer` as soon as every active module has answered sensor frame k, woken by
//! their frames, or at the deadline (default 10 ms after the sensor frame), whichever comes
//! first (a wake reads only the topics of the slots that answered: see `gather`); a module that
//! has not answered by then is judged by its staleness policy. It publishes the command at once;
//! no allocation, lock, log line or blocking call but the wait itself inside the loop. In
//! lockstep: tick k is composed once every module has answered sensor tick k and the supervisor
//! has answered every event raised so far (so a switch caused at tick k is known before tick
//! k + 1).
//!
//! After each command it publishes what it composed (a `ComposedFrame`: the frames it held, the
//! set in force, the command, F* and G*) for the recorder and the Foxglove bridge: one more
//! copy into shared memory, from a frame it keeps, with safe overflow, so no observer (slow,
//! dead or absent) can hold it back. It records nothing itself.

use super::{Mode, NodeArgs, POLL, Status};
use anyhow::Context;
use composer::{DEFAULT_POLICIES, OnStale, StalenessPolicy, TickComposer};
use frames::{
    ActiveSetFrame, ComposedFrame, DirectionGrid, MAX_MODULES, ModuleId, ModuleMask, MotorCommand,
    NodeState, PotentialFrame, Tick, TickPeriod,
};
use ipc::{AnswerListener, IpcNode, Publisher, Subscriber, Topic, WaitOutcome, Waiter, topics};
use map::scenario::Scenario;
use std::str::FromStr;
use std::time::Instant;

/// Real time, fixed offset: until this work tick k was composed 25 ms after sensor frame k,
/// whatever had come (`--compose fixed-offset --compose-deadline-ms 25`); the bench measures it
/// beside composing on answers.
pub const FORMER_FIXED_OFFSET_MS: u64 = 25;

/// Real time, composing on answers: the default deadline after the sensor frame, ms.
pub const DEFAULT_COMPOSE_DEADLINE_MS: u64 = 10;

/// When a real-time composer composes tick k: `--compose`, and a launch entry's `compose`
/// (`on-answers` or `fixed-offset` in both).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Compose {
    /// As soon as every active module has answered sensor frame k, at the latest at the
    /// deadline (`--compose-deadline-ms` after the sensor frame).
    #[default]
    OnAnswers,
    /// At the deadline, whatever has come: the old way, kept for the bench's comparison.
    FixedOffset,
}

/// The real-time composer's timing, from the command line.
#[derive(Clone, Copy, Debug)]
struct ComposeTiming {
    on_answers: bool,
    /// After sensor frame k's grid point, ns.
    deadline_ns: u64,
}

impl ComposeTiming {
    /// The timing `args` ask for at `period`: the deadline is cut to 9/10 of a tick shorter
    /// than `--compose-deadline-ms`, so that a command composed at it, even [`late_ns`] late, is
    /// out before the next sensor frame.
    fn of(args: &NodeArgs, period: TickPeriod) -> Self {
        Self {
            on_answers: args.compose == Compose::OnAnswers,
            deadline_ns: (args.compose_deadline_ms * 1_000_000).min(period.ns() / 10 * 9),
        }
    }
}

/// Real time: a wake-up later than this after its grid point is a deadline miss: a tenth of
/// the tick (5 ms of the paper's 50).
pub const fn late_ns(period: TickPeriod) -> u64 {
    period.ns() / 10
}

/// A module of the launch as the composer sees it: `SLOT:MAX_AGE_TICKS:drop|stop`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModulePolicyArg {
    /// The module's slot.
    pub module: ModuleId,
    /// Its staleness policy.
    pub policy: StalenessPolicy,
}

impl FromStr for ModulePolicyArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let parts: Vec<&str> = s.split(':').collect();
        let [slot, age, action] = parts[..] else {
            return Err(format!("{s:?}: expected SLOT:MAX_AGE_TICKS:drop|stop"));
        };
        let slot: u8 = slot
            .parse()
            .ok()
            .filter(|&n| (n as usize) < MAX_MODULES)
            .ok_or_else(|| format!("{s:?}: the slot must be 0 to {}", MAX_MODULES - 1))?;
        let max_age_ticks = age
            .parse()
            .map_err(|_| format!("{s:?}: {age:?} is not a tick count"))?;
        let on_stale = match action {
            "drop" => OnStale::Drop,
            "stop" => OnStale::Stop,
            other => return Err(format!("{s:?}: {other:?} is neither drop nor stop")),
        };
        Ok(Self {
            module: ModuleId(slot),
            policy: StalenessPolicy {
                max_age_ticks,
                on_stale,
            },
        })
    }
}

impl std::fmt::Display for ModulePolicyArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let action = match self.policy.on_stale {
            OnStale::Drop => "drop",
            OnStale::Stop => "stop",
        };
        write!(
            f,
            "{}:{}:{action}",
            self.module.0, self.policy.max_age_ticks
        )
    }
}

struct Inputs {
    present: ModuleMask,
    potentials: Vec<(ModuleId, Subscriber<PotentialFrame>)>,
    /// Per slot, its subscriber's index in `potentials` (meaningful for the present slots).
    index: [u8; MAX_MODULES],
    active: Subscriber<ActiveSetFrame>,
    frame: PotentialFrame,
    set: ActiveSetFrame,
    events_handled: u64,
}

impl Inputs {
    fn new(
        present: ModuleMask,
        potentials: Vec<(ModuleId, Subscriber<PotentialFrame>)>,
        active: Subscriber<ActiveSetFrame>,
        grid: DirectionGrid,
    ) -> Self {
        let mut index = [0; MAX_MODULES];
        for (i, (module, _)) in potentials.iter().enumerate() {
            index[module.index()] = i as u8;
        }
        Self {
            present,
            potentials,
            index,
            active,
            frame: PotentialFrame::empty(ModuleId::AVOID, grid),
            set: ActiveSetFrame::default(),
            events_handled: 0,
        }
    }

    /// Offers every new frame and active set to `composer`.
    fn drain(&mut self, composer: &mut TickComposer) {
        self.drain_slots(composer, self.present);
    }

    /// Offers the new frames of the present modules of `slots`, and a new active set, to
    /// `composer`: the reads after an answers wake, one per slot that answered. Returns whether
    /// an active set came.
    fn drain_slots(&mut self, composer: &mut TickComposer, slots: ModuleMask) -> bool {
        for module in ModuleMask(slots.0 & self.present.0).iter() {
            let (_, subscriber) = &self.potentials[usize::from(self.index[module.index()])];
            if subscriber.latest_into(&mut self.frame) {
                composer.offer(&self.frame);
            }
        }
        let set = self.active.latest_into(&mut self.set);
        if set {
            self.events_handled = self.events_handled.max(self.set.events_handled);
            composer.offer_active_set(&self.set);
        }
        set
    }

    /// The modules whose kept frame answers `tick`, and how many of those frames raise an event.
    fn answered(&self, composer: &TickComposer, tick: Tick) -> (ModuleMask, u64) {
        let mut answered = ModuleMask::EMPTY;
        let mut events = 0;
        for module in self.present.iter() {
            if let Some(frame) = composer.latest(module.index())
                && frame.header.tick == tick
            {
                answered = answered.with(module);
                events += u64::from(frame.event != 0);
            }
        }
        (answered, events)
    }
}

pub(super) fn run(
    node: &IpcNode,
    args: &NodeArgs,
    scenario: &Scenario,
    status: &mut Status,
) -> anyhow::Result<()> {
    let grid = DirectionGrid::new(scenario.robot.directions).context("robot.directions")?;
    let mut policies = DEFAULT_POLICIES;
    let mut present = ModuleMask::EMPTY;
    for m in &args.modules {
        policies[m.module.index()] = m.policy;
        present = present.with(m.module);
    }
    if present.is_empty() {
        present = ModuleMask::of(&ModuleId::BUILT_IN);
    }
    let mut composer = TickComposer::new(args.method.composer_config(scenario), grid, policies);
    composer.set_present(present);
    composer.set_tick_period(scenario.tick_period);
    let mut potentials = Vec::new();
    let mut topics = vec![Topic::ActiveSet];
    for module in present.iter() {
        potentials.push((module, node.subscriber(topics::potential(module))?));
        topics.push(Topic::Potential(module));
    }
    let mut inputs = Inputs::new(
        present,
        potentials,
        node.subscriber(topics::ACTIVE_SET)?,
        grid,
    );
    let commands = node.publisher::<MotorCommand>(topics::COMMAND)?;
    let mut observed = Observed {
        publisher: node.publisher::<ComposedFrame>(topics::COMPOSED)?,
        frame: Box::new(ComposedFrame::empty(grid)),
    };
    let waiter = node.waiter(&topics)?;
    let answers = node.answer_listener()?;
    status.publish(NodeState::Ready);
    let Some(go) = super::wait_for_go(&inputs.active, &waiter, status)? else {
        return Ok(());
    };
    inputs.events_handled = go.events_handled;
    inputs.set = go;
    composer.offer_active_set(&go);
    status.publish(NodeState::Running);
    let mut ports: Vec<&dyn ipc::Connect> = vec![&inputs.active, &commands, &observed.publisher];
    ports.extend(
        inputs
            .potentials
            .iter()
            .map(|(_, p)| p as &dyn ipc::Connect),
    );
    super::connect_before_the_first_tick(status, &ports);
    drop(ports);
    match args.mode {
        Mode::Lockstep => lockstep(
            args,
            &mut composer,
            &mut inputs,
            &commands,
            &waiter,
            status,
            &mut observed,
        ),
        Mode::Realtime => {
            let start_ns = super::start_ns(args, &go);
            let timing = ComposeTiming::of(args, scenario.tick_period);
            tracing::info!(
                start_ns,
                tick = %scenario.tick_period,
                deadline_us = timing.deadline_ns / 1_000,
                "composing on the real-time grid"
            );
            // Nothing is logged from inside the real-time loop, not even by iceoryx2 on a
            // failure there (counted as a fault instead): its thread has no subscriber while it
            // runs, so an event there costs a thread-local look-up and writes nothing.
            let result = tracing::dispatcher::with_default(&tracing::Dispatch::none(), || {
                realtime(
                    args,
                    timing,
                    scenario.tick_period,
                    start_ns,
                    node,
                    &mut composer,
                    &mut inputs,
                    &commands,
                    &answers,
                    status,
                    &mut observed,
                )
            });
            let faults = status.counters().faults;
            if faults > 0 {
                tracing::warn!(faults, "publishing failed in the real-time loop");
            }
            result
        }
    }
}

/// What the composer publishes for observers after each command.
struct Observed {
    publisher: Publisher<ComposedFrame>,
    /// Filled in place every tick: allocated once, before the loop.
    frame: Box<ComposedFrame>,
}

impl Observed {
    /// Publishes what `composer` just composed into `command` (as published), with the wake-up's
    /// lateness in real time. Copies only; a failed publish is counted in `errors`.
    fn publish(
        &mut self,
        composer: &TickComposer,
        command: &MotorCommand,
        now_ns: Option<u64>,
        lateness_ns: u64,
        skipped_periods: u64,
    ) -> bool {
        let f = &mut *self.frame;
        f.header = command.header;
        f.now_ns = now_ns.unwrap_or(0);
        f.has_now = u8::from(now_ns.is_some());
        f.lateness_ns = lateness_ns;
        f.skipped_periods = skipped_periods;
        f.present = ModuleMask::EMPTY;
        for (slot, out) in f.frames.iter_mut().enumerate() {
            if let Some(frame) = composer.latest(slot) {
                *out = *frame;
                f.present = f.present.with(ModuleId(slot as u8));
            }
        }
        f.active = *composer.active_set();
        f.command = *command;
        let composition = composer.composition();
        let composed = composition.composed();
        f.composed[..composed.len()].copy_from_slice(composed);
        match composition.speed_cap() {
            Some(cap) => {
                f.speed_cap[..cap.len()].copy_from_slice(cap);
                f.has_speed_cap = 1;
            }
            None => f.has_speed_cap = 0,
        }
        self.publisher.publish(f).is_ok()
    }
}

fn lockstep(
    args: &NodeArgs,
    composer: &mut TickComposer,
    inputs: &mut Inputs,
    commands: &Publisher<MotorCommand>,
    waiter: &Waiter,
    status: &mut Status,
    observed: &mut Observed,
) -> anyhow::Result<()> {
    let timeout = std::time::Duration::from_millis(args.timeout_ms);
    // The events raised before the tick being composed, all of them handled by the supervisor.
    // A restarted composer does not know that count (the supervisor's is cumulative over the
    // run): it learns it at its first tick, once the supervisor has handled that tick's events.
    let mut events_seen = (args.generation == 0).then_some(0);
    let first = if args.generation == 0 {
        0
    } else {
        resume_tick(composer, inputs, waiter, status)?
    };
    for tick in first.. {
        let asked = Instant::now();
        let mut fault_counted = false;
        let mut spin = args.spin();
        loop {
            inputs.drain(composer);
            let (answered, events) = inputs.answered(composer, tick);
            if answered == inputs.present {
                match events_seen {
                    Some(seen) if inputs.events_handled >= seen + events => {
                        events_seen = Some(seen + events);
                        break;
                    }
                    None if events == 0 || inputs.set.header.tick >= tick => {
                        events_seen = Some(inputs.events_handled);
                        break;
                    }
                    _ => {}
                }
            }
            if spin.again() {
                continue;
            }
            if let WaitOutcome::TerminationRequested = waiter.wait(POLL)? {
                return Ok(());
            }
            status.heartbeat();
            // A restarted driver only gets the last command once the composer sends again or
            // updates its connections; in lockstep nothing is sent while we wait. Likewise a
            // restarted recorder and the history of composed ticks it has to write.
            let _ = commands.update_connections();
            let _ = observed.publisher.update_connections();
            if !fault_counted && asked.elapsed() > timeout {
                status.counters().faults += 1;
                fault_counted = true;
            }
        }
        let mut command = composer.compose(tick, None);
        command.header.generation = args.generation;
        command.header.stamp_ns = composer.tick_period().stamp_ns(tick);
        // What was composed goes out before the command: a composer killed between the two
        // leaves a tick recorded but not driven, which its successor composes again, never a
        // tick driven but not recorded.
        if !observed.publish(composer, &command, None, 0, 0) {
            status.counters().faults += 1;
        }
        commands.publish(&command).context("publishing a command")?;
        status.counters().fail_safe_ticks = composer.counters().fail_safe_ticks;
        status.tick(tick);
    }
    Ok(())
}

/// Real time: gathers the modules' answers to sensor frame `next` into `composer` until every
/// awaited module has answered it (composing on answers) or `deadline_ns` has come. False when
/// termination was requested meanwhile.
///
/// Linear in the modules: a wake reads only the topics of the slots that woke it
/// ([`ipc::Answers`]) and asks only about them whether they have answered; every slot is read
/// only at the deadline, and first when `read_all_first` (a composer's first tick).
///
/// Invariant: every frame on a slot's topic is offered to `composer` before the tick is
/// composed if its notification was consumed by then, and every frame at all if the tick is
/// composed at its deadline. Why: a module sends its frame, then notifies the answers service
/// with its slot's id; only this wait consumes those notifications, and after each wait it reads
/// the topic of every slot reported (every slot when an answer named none). So:
/// - notifications of one slot coalesce (the listener's event state is a counter per id): the
///   slot is read once, and its topic yields the newest frame, the one that counts;
/// - a notification whose frame an earlier read took (sent between a wait and its read) costs
///   one empty read at the next wait;
/// - notifications still pending when a tick is composed on answers are consumed by the next
///   tick's first wait, which reads their slots then;
/// - frames no notification to this listener covers (sent before it existed: a restarted
///   composer; a writer whose notify failed after its send) are read by the full reads.
#[allow(clippy::too_many_arguments)]
fn gather(
    timing: ComposeTiming,
    deadline_ns: u64,
    next: Tick,
    read_all_first: bool,
    node: &IpcNode,
    composer: &mut TickComposer,
    inputs: &mut Inputs,
    answers: &AnswerListener,
) -> anyhow::Result<bool> {
    if read_all_first {
        inputs.drain(composer);
    } else {
        // The active set alone: the set awaited at `next` may have come since the last tick.
        inputs.drain_slots(composer, ModuleMask::EMPTY);
    }
    let mut awaited = composer.awaited(next);
    let mut missing = composer.unanswered(next, awaited);
    loop {
        if timing.on_answers && !awaited.is_empty() && missing.is_empty() {
            return Ok(true);
        }
        let now = ipc::monotonic_ns();
        if now >= deadline_ns {
            // Whatever came by the deadline counts, notified or not.
            inputs.drain(composer);
            return Ok(true);
        }
        if timing.on_answers {
            // The modules' frames wake this wait (one listener, no allocation); a module that
            // does not answer in time is judged by its staleness policy.
            let rest = std::time::Duration::from_nanos(deadline_ns - now);
            let woken = answers
                .wait(rest)
                .context("waiting for the modules' answers")?;
            let read = woken.to_read(inputs.present);
            if inputs.drain_slots(composer, read) {
                // The set awaited at `next` may have changed: ask about every module again.
                awaited = composer.awaited(next);
                missing = composer.unanswered(next, awaited);
            } else {
                // A module read may also have gone back (a restarted one answering an older
                // tick): the modules read are asked again, the others keep their answer.
                missing = ModuleMask((missing.0 & !read.0) | composer.unanswered(next, read).0);
            }
        } else {
            ipc::sleep_until_ns(deadline_ns);
        }
        if node.termination_requested() {
            return Ok(false);
        }
    }
}

/// A restarted composer in lockstep: the tick to resume at is the newest tick the modules have
/// answered (the run stood still at it while the composer was gone).
fn resume_tick(
    composer: &mut TickComposer,
    inputs: &mut Inputs,
    waiter: &Waiter,
    status: &mut Status,
) -> anyhow::Result<Tick> {
    loop {
        inputs.drain(composer);
        let newest = inputs
            .present
            .iter()
            .filter_map(|m| composer.latest(m.index()).map(|f| f.header.tick))
            .max();
        if let Some(tick) = newest {
            return Ok(tick);
        }
        if let WaitOutcome::TerminationRequested = waiter.wait(POLL)? {
            return Ok(0);
        }
        status.heartbeat();
    }
}

#[allow(clippy::too_many_arguments)]
fn realtime(
    args: &NodeArgs,
    timing: ComposeTiming,
    period: TickPeriod,
    start_ns: u64,
    node: &IpcNode,
    composer: &mut TickComposer,
    inputs: &mut Inputs,
    commands: &Publisher<MotorCommand>,
    answers: &AnswerListener,
    status: &mut Status,
    observed: &mut Observed,
) -> anyhow::Result<()> {
    // Tick k's deadline is a grid point: sensor frame k's time plus the deadline. A restarted
    // composer joins the grid under way: its first deadline is the next grid point, so its
    // lateness counts from its own start, not from the run's tick 0.
    let grid_ns = start_ns + timing.deadline_ns;
    let mut next = ipc::first_index_from(grid_ns, period.ns(), ipc::monotonic_ns());
    let mut publish_errors = 0u64;
    let mut first = true;
    loop {
        let deadline_ns = grid_ns + period.stamp_ns(next);
        if !gather(
            timing,
            deadline_ns,
            next,
            first,
            node,
            composer,
            inputs,
            answers,
        )? || node.termination_requested()
        {
            return Ok(());
        }
        first = false;
        // Lateness past the deadline (0 when composed on the answers, before it).
        let wake = ipc::grid_step(grid_ns, period.ns(), next, ipc::monotonic_ns());
        let tick = wake.index;
        if wake.skipped > 0 {
            // The machine stalled past later deadlines: their frames are in, compose the newest.
            inputs.drain(composer);
        }
        let mut command = composer.compose(tick, Some(wake.woke_ns));
        command.header.generation = args.generation;
        command.header.stamp_ns = ipc::monotonic_ns();
        // Counted, never logged here: the loop does no I/O besides shared memory.
        publish_errors += u64::from(commands.publish(&command).is_err());
        // For the recorder and viewers: copies into shared memory, never waiting for them.
        publish_errors += u64::from(!observed.publish(
            composer,
            &command,
            Some(wake.woke_ns),
            wake.lateness_ns,
            wake.skipped,
        ));
        let counters = status.counters();
        counters.skipped_periods += wake.skipped;
        counters.max_lateness_ns = counters.max_lateness_ns.max(wake.lateness_ns);
        counters.faults = publish_errors;
        counters.fail_safe_ticks = composer.counters().fail_safe_ticks;
        if wake.lateness_ns > late_ns(period) {
            counters.deadline_misses += 1;
        }
        status.tick(tick);
        next = tick + 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use composer::ComposerConfig;

    const TIMING: ComposeTiming = ComposeTiming {
        on_answers: true,
        deadline_ns: 0,
    };

    /// A composer process's inputs on slots `slots` of a run of its own, every one active, with
    /// a publisher per slot; `body` gets them, then the run's files are removed.
    fn with_slots(
        slots: &[ModuleId],
        body: impl FnOnce(
            &IpcNode,
            &mut TickComposer,
            &mut Inputs,
            &AnswerListener,
            &[Publisher<PotentialFrame>],
        ),
    ) {
        let run = ipc::RunId::fresh();
        {
            let node = IpcNode::create(&run, "composer-test").unwrap();
            let grid = DirectionGrid::paper();
            let present = ModuleMask::of(slots);
            let mut composer = TickComposer::new(ComposerConfig::DEFAULT, grid, DEFAULT_POLICIES);
            composer.set_present(present);
            let mut set = ActiveSetFrame {
                modules: present,
                epoch: 1,
                ..ActiveSetFrame::default()
            };
            set.gains = [1.0; MAX_MODULES];
            composer.offer_active_set(&set);
            let potentials = slots
                .iter()
                .map(|m| (*m, node.subscriber(topics::potential(*m)).unwrap()))
                .collect();
            let active = node.subscriber(topics::ACTIVE_SET).unwrap();
            let mut inputs = Inputs::new(present, potentials, active, grid);
            let answers = node.answer_listener().unwrap();
            let publishers: Vec<_> = slots
                .iter()
                .map(|m| node.publisher(topics::potential(*m)).unwrap())
                .collect();
            body(&node, &mut composer, &mut inputs, &answers, &publishers);
        }
        ipc::remove_run_resources(&run).unwrap();
    }

    fn answer(module: ModuleId, tick: Tick) -> PotentialFrame {
        let mut frame = PotentialFrame::empty(module, DirectionGrid::paper());
        frame.header.tick = tick;
        frame.header.stamp_ns = ipc::monotonic_ns();
        frame
    }

    fn far_deadline() -> u64 {
        ipc::monotonic_ns() + 5_000_000_000
    }

    #[test]
    fn a_tick_is_gathered_from_the_slots_that_answered_long_before_its_deadline() {
        let slots = [ModuleId(3), ModuleId(17)];
        with_slots(&slots, |node, composer, inputs, answers, _| {
            let run = node.run().clone();
            let deadline = far_deadline();
            // The tick starts before the answers come: they arrive during the wait, from another
            // thread's node, as from module processes (which stay: a gone writer's frames go
            // with it).
            let (done, gathered) = std::sync::mpsc::channel::<()>();
            let writer = std::thread::spawn(move || {
                let node = IpcNode::create(&run, "modules").unwrap();
                let publishers: Vec<_> = slots
                    .iter()
                    .map(|m| node.publisher(topics::potential(*m)).unwrap())
                    .collect();
                std::thread::sleep(std::time::Duration::from_millis(20));
                for (publisher, module) in publishers.iter().zip(slots) {
                    publisher.publish(&answer(module, 5)).unwrap();
                }
                let _ = gathered.recv();
            });
            assert!(gather(TIMING, deadline, 5, false, node, composer, inputs, answers).unwrap());
            done.send(()).unwrap();
            writer.join().unwrap();
            assert!(
                ipc::monotonic_ns() < deadline - 4_000_000_000,
                "gathered at the deadline, not on the answers"
            );
            assert!(composer.answered_all(5));
        });
    }

    #[test]
    fn a_frame_whose_notification_merged_with_an_earlier_ones_is_still_composed() {
        let slots = [ModuleId(0), ModuleId(3), ModuleId(17)];
        with_slots(&slots, |node, composer, inputs, answers, publishers| {
            // Tick 4: every module answers and is read.
            for (publisher, module) in publishers.iter().zip(slots) {
                publisher.publish(&answer(module, 4)).unwrap();
            }
            assert!(
                gather(
                    TIMING,
                    far_deadline(),
                    4,
                    true,
                    node,
                    composer,
                    inputs,
                    answers
                )
                .unwrap()
            );
            // Tick 5 starts: slots 0 and 17 answer at once (read by the tick's first read)...
            publishers[0].publish(&answer(slots[0], 5)).unwrap();
            publishers[2].publish(&answer(slots[2], 5)).unwrap();
            inputs.drain(composer);
            // ... while slot 3 answers tick 5 twice before any wait: its second notification
            // merges with its first, and the slot, woken once, gives the newest frame.
            publishers[1].publish(&answer(slots[1], 5)).unwrap();
            let mut newest = answer(slots[1], 5);
            newest.pf_mut()[0] = 0.25;
            publishers[1].publish(&newest).unwrap();
            assert!(
                gather(
                    TIMING,
                    far_deadline(),
                    5,
                    false,
                    node,
                    composer,
                    inputs,
                    answers
                )
                .unwrap()
            );
            assert!(composer.answered_all(5));
            assert_eq!(composer.latest(3).unwrap().pf()[0], 0.25);
            let command = composer.compose(5, Some(ipc::monotonic_ns()));
            assert_eq!(command.composed, ModuleMask::of(&slots));
            // Every notification is consumed: tick 6 waits for its answers, here to its deadline.
            let deadline = ipc::monotonic_ns() + 30_000_000;
            assert!(gather(TIMING, deadline, 6, false, node, composer, inputs, answers).unwrap());
            assert!(ipc::monotonic_ns() >= deadline);
            assert!(!composer.answered_all(6));
        });
    }

    #[test]
    fn a_frame_whose_notification_was_lost_is_read_at_the_first_tick_or_at_the_deadline() {
        let slots = [ModuleId(1), ModuleId(9)];
        with_slots(&slots, |node, composer, inputs, answers, publishers| {
            // A composer's first tick: frames sent before it listened are read at once.
            publishers[0].publish(&answer(slots[0], 2)).unwrap();
            publishers[1].publish(&answer(slots[1], 2)).unwrap();
            // The notifications are lost (consumed here): only full reads see these frames.
            answers.try_wait().unwrap();
            let deadline = far_deadline();
            assert!(gather(TIMING, deadline, 2, true, node, composer, inputs, answers).unwrap());
            assert!(ipc::monotonic_ns() < deadline - 4_000_000_000);
            assert!(composer.answered_all(2));
            // Later ticks: such a frame waits for the deadline's full read, and counts.
            publishers[0].publish(&answer(slots[0], 3)).unwrap();
            publishers[1].publish(&answer(slots[1], 3)).unwrap();
            answers.try_wait().unwrap();
            let deadline = ipc::monotonic_ns() + 30_000_000;
            assert!(gather(TIMING, deadline, 3, false, node, composer, inputs, answers).unwrap());
            assert!(ipc::monotonic_ns() >= deadline);
            assert!(composer.answered_all(3));
        });
    }
}
