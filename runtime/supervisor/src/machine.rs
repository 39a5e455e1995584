//! The supervisor as one state machine ([`Supervisor`]): it is told what the shell saw (a child
//! ended, a status report, an event, a request, a frame, the time) and answers with what to do
//! ([`Action`]: start, kill, promote a standby, reply, publish the mission, end the run).
//!
//! It keeps, per process of the run (a [`Member`], indexed as the shell keeps its children),
//! whether it runs, why it is being killed, when its next generation is due, its generation and
//! pid, its restart window, its liveness and its counters; and for the run the event gate, the
//! `--chaos` clocks and how far the robot got. It reads no clock and does no I/O: `now` is an
//! argument of every call, so every decision is unit-tested with a made-up time.

use crate::death::{self, Death, EndCause, Exit, KillReason, Kind, RestartPolicy, Verdict};
use crate::events::EventGate;
use crate::liveness::Liveness;
use crate::restart::RestartWindow;
use crate::takeover::{
    ChaosClock, RestartAnswer, RestartTarget, StandbyView, Takeover, next_generation,
    on_primary_death, restart_request,
};
use std::time::{Duration, Instant};

/// The event loop's longest wait: how often it looks at the watchdog, the chaos schedule and the
/// progress line when no frame wakes it.
pub const LOOP_PERIOD: Duration = Duration::from_millis(50);

/// While a killed child has not been reaped yet, the loop looks again this soon (SIGKILL takes
/// well under a millisecond to end a process; the restart follows the reap).
pub const REAP_POLL: Duration = Duration::from_millis(2);

/// How the run is paced, as far as timing a restart goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pace {
    /// Lockstep: a restarted module is back with its first frame (the composer waits for it).
    Lockstep,
    /// Real time: with the first command composed at or after its first frame's tick.
    Realtime,
}

/// Which part of a run this supervisor keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The robot's: it follows the mission and ends the run at the step limit.
    Robot {
        /// The scenario's step limit.
        max_steps: u64,
    },
    /// Another host's: it ends its part when the robot's host has been silent this long.
    Host {
        /// The longest silence of the robot's host.
        robot_silence: Duration,
    },
}

/// The run as the machine needs it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Config {
    /// How the run is paced.
    pub pace: Pace,
    /// Which part this is.
    pub part: Part,
    /// `--chaos` faults: the process to kill and every how many ticks.
    pub chaos: Vec<(String, u64)>,
}

/// One process of the launch, as the machine needs it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MemberConfig {
    /// Its launch name (a primary and its standby share it).
    pub name: String,
    /// What it is to the run when it dies.
    pub kind: Kind,
    /// Its launch entry's restart policy.
    pub policy: RestartPolicy,
    /// Its restart window, most restarts and backoff.
    pub window: RestartWindow,
    /// Silent past this, it is stale.
    pub stale_limit: Duration,
    /// Alive and silent past this, the watchdog kills it.
    pub watchdog_limit: Duration,
    /// Added to the watchdog's limit until a new generation first reports.
    pub startup_grace: Duration,
    /// It publishes potential frames (a module): its restart is timed to its first frame; else
    /// (the composer) to its first command.
    pub publishes_potentials: bool,
    /// Its launch entry has a hot standby (both records say so).
    pub has_standby: bool,
}

/// What a process's own last status report said.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Reported {
    /// Opening its ports.
    Starting,
    /// Ready to work (a standby: following its primary).
    Ready,
    /// Working.
    Running,
    /// Ending, normally or on an error.
    Ending,
}

/// A restart under way, from the kill (or the death) to the new generation's first output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Restarting {
    /// When the old generation was killed or found dead.
    pub since: Instant,
    /// The new generation was told the mission again once it was ready.
    pub announced: bool,
    /// The tick of the new generation's first frame.
    pub first_frame_tick: Option<u64>,
    /// A standby took over: timed to its first frame, as a failover.
    pub failover: bool,
}

impl Restarting {
    fn new(since: Instant) -> Self {
        Self {
            since,
            announced: false,
            first_frame_tick: None,
            failover: false,
        }
    }
}

/// One process of the run, as the machine keeps it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Member {
    config: MemberConfig,
    pid: u32,
    generation: u32,
    alive: bool,
    killed: Option<KillReason>,
    restart_due: Option<Instant>,
    restarting: Option<Restarting>,
    reply_to: Option<(u64, u32)>,
    reported: Option<Reported>,
    liveness: Liveness,
    standby: bool,
    restarts: u32,
    watchdog_restarts: u32,
    failovers: u32,
}

impl Member {
    /// Its launch entry.
    pub fn config(&self) -> &MemberConfig {
        &self.config
    }
    /// The pid of its current (or last) generation.
    pub fn pid(&self) -> u32 {
        self.pid
    }
    /// Its generation.
    pub fn generation(&self) -> u32 {
        self.generation
    }
    /// Its process runs (started and not reaped).
    pub fn alive(&self) -> bool {
        self.alive
    }
    /// Why the machine had it killed, while it is not reaped.
    pub fn killed(&self) -> Option<KillReason> {
        self.killed
    }
    /// Dead and reaped: when its next generation is due.
    pub fn restart_due(&self) -> Option<Instant> {
        self.restart_due
    }
    /// A restart under way.
    pub fn restarting(&self) -> Option<Restarting> {
        self.restarting
    }
    /// Its reports: when it was last heard, stale episodes, the longest silence.
    pub fn liveness(&self) -> &Liveness {
        &self.liveness
    }
    /// A hot standby (its record lies right after its primary's).
    pub fn standby(&self) -> bool {
        self.standby
    }
    /// Restarts so far (a standby's not counted).
    pub fn restarts(&self) -> u32 {
        self.restarts
    }
    /// Restarts after the watchdog killed it.
    pub fn watchdog_restarts(&self) -> u32 {
        self.watchdog_restarts
    }
    /// Times a standby took over from this process.
    pub fn failovers(&self) -> u32 {
        self.failovers
    }
}

/// How a `pfnav restart` or `pfnav stop` is answered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplyOutcome {
    /// Its next generation started (or its standby took over).
    Restarted,
    /// No process of that name.
    UnknownProcess,
    /// Never restarted.
    NotRestartable,
    /// Restarting already.
    Busy,
    /// The run ends, as asked.
    Stopping,
}

/// Why the run (or this host's part) ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The robot reached the goal.
    Goal,
    /// The scenario's step limit.
    StepLimit,
    /// SIGINT or SIGTERM.
    Interrupted,
    /// `pfnav stop`.
    Stopped,
    /// Another host's part: the robot's supervisor announced the run's end.
    RunEnded,
    /// Another host's part: the robot's host fell silent.
    RobotSilent,
    /// A death the run does not survive.
    Died {
        /// Who died.
        member: usize,
        /// What its death means.
        cause: EndCause,
        /// Why the machine had it killed, if it did.
        reason: Option<KillReason>,
    },
}

/// What the shell is to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// Start generation `generation` of `member` (a standby when `standby`), then say
    /// [`Input::Started`].
    Start {
        /// Whom.
        member: usize,
        /// The generation to start.
        generation: u32,
        /// As a standby.
        standby: bool,
    },
    /// Kill `member` (SIGKILL); its death comes as [`Input::Exited`].
    Kill {
        /// Whom.
        member: usize,
        /// Why.
        reason: KillReason,
    },
    /// A restart of `member` begins: its timing starts now.
    RestartUnderWay {
        /// Whom.
        member: usize,
    },
    /// The generation of `member` ended: its counters join its ended generations' and its
    /// status is forgotten.
    GenerationEnded {
        /// Whom.
        member: usize,
    },
    /// The standby now at `primary` took over; the dead primary's record, now at `standby`,
    /// becomes a fresh standby's (its start follows as a [`Action::Start`]). Swap the two.
    Promote {
        /// Where the promoted standby now is.
        primary: usize,
        /// Where the dead primary's record now is.
        standby: usize,
    },
    /// Announce that generation `generation` of `member` started (a restart notice).
    AnnounceRestart {
        /// Whom.
        member: usize,
        /// Its new generation.
        generation: u32,
        /// The run's tick then (0 for a takeover).
        tick: u64,
    },
    /// Answer request `request_id`.
    Reply {
        /// The request.
        request_id: u64,
        /// The answer.
        outcome: ReplyOutcome,
        /// The pid restarted (0 unless restarted).
        old_pid: u32,
        /// Its successor's pid (0 unless restarted).
        new_pid: u32,
        /// Its successor's generation (0 unless restarted).
        generation: u32,
    },
    /// A process that dies too often and need not run: it stays down, the run goes on.
    StayDown {
        /// Whom.
        member: usize,
        /// Deaths within its window.
        deaths: usize,
    },
    /// Handle the event (the mission state machine, the notice, the mission's publication).
    HandleEvent {
        /// The state entered at the previous event was in force for a whole tick before it.
        previous_state_in_force: bool,
    },
    /// Publish the mission again (a restarted process is ready for it).
    PublishMission,
    /// The first frame of `member`'s new generation came (its stamp times a failover).
    FirstFrame {
        /// Whom.
        member: usize,
    },
    /// The restart of `member` is over: its new generation's output is composed.
    RestartTimed {
        /// Whom.
        member: usize,
        /// When it began.
        since: Instant,
        /// A takeover, not a restart.
        failover: bool,
    },
    /// The run ends.
    EndRun(End),
}

/// What the shell saw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input<'a> {
    /// SIGINT or SIGTERM is pending: deaths from now on are the run's end, not failures.
    Terminating,
    /// SIGINT or SIGTERM woke the loop.
    Interrupted,
    /// `member`'s child ended (reaped).
    Exited {
        /// Whom.
        member: usize,
        /// How.
        exit: Exit,
    },
    /// The generation asked for by [`Action::Start`] runs as `pid`.
    Started {
        /// Whom.
        member: usize,
        /// Its pid.
        pid: u32,
    },
    /// A status report of `member`'s own pid.
    Heard {
        /// Whom.
        member: usize,
        /// Its state.
        state: Reported,
    },
    /// A mission event of tick `tick` (`goal`: the GOAL event).
    Event {
        /// Its tick.
        tick: u64,
        /// It is the goal.
        goal: bool,
    },
    /// `pfnav restart NAME`.
    RestartRequested {
        /// The process named.
        name: &'a str,
        /// The request.
        request_id: u64,
    },
    /// `pfnav stop`.
    StopRequested {
        /// The request.
        request_id: u64,
    },
    /// A potential frame of generation `generation` from `member`'s slot.
    Frame {
        /// Whose slot.
        member: usize,
        /// Its generation.
        generation: u32,
        /// Its tick.
        tick: u64,
    },
    /// The latest command (the default, tick 0 of generation 0, before any).
    Command {
        /// Its tick.
        tick: u64,
        /// The composer's generation that composed it.
        generation: u32,
    },
    /// Another host's part: a sensor frame of tick `tick` came from the robot's host.
    RobotHeard {
        /// Its tick.
        tick: u64,
    },
    /// Another host's part: the robot's supervisor announced the run's end.
    RunEndAnnounced,
    /// The loop's turn at `tick` (the robot's latest): chaos, the watchdog, due starts, the
    /// step limit or the robot's silence.
    Tick {
        /// The run's tick.
        tick: u64,
    },
}

/// The supervisor's state: its members and the run's.
#[derive(Clone, Debug)]
pub struct Supervisor {
    config: Config,
    members: Vec<Member>,
    chaos: Vec<(String, ChaosClock)>,
    gate: EventGate,
    terminating: bool,
    tick: u64,
    robot_heard: Option<Instant>,
}

impl Supervisor {
    /// A run with no process yet.
    pub fn new(config: Config) -> Self {
        let chaos = config
            .chaos
            .iter()
            .map(|(name, every)| (name.clone(), ChaosClock::new(*every)))
            .collect();
        Self {
            config,
            members: Vec::new(),
            chaos,
            gate: EventGate::default(),
            terminating: false,
            tick: 0,
            robot_heard: None,
        }
    }

    /// A first generation, started by the shell at `now` as `pid`: its index.
    pub fn add(
        &mut self,
        config: MemberConfig,
        pid: u32,
        generation: u32,
        standby: bool,
        now: Instant,
    ) -> usize {
        self.members.push(Member {
            config,
            pid,
            generation,
            alive: true,
            killed: None,
            restart_due: None,
            restarting: None,
            reply_to: None,
            reported: None,
            liveness: Liveness::started(now),
            standby,
            restarts: 0,
            watchdog_restarts: 0,
            failovers: 0,
        });
        self.members.len() - 1
    }

    /// The members, indexed as they were added (a takeover swaps two).
    pub fn members(&self) -> &[Member] {
        &self.members
    }

    /// Member `member`.
    pub fn member(&self, member: usize) -> &Member {
        &self.members[member]
    }

    /// The run's tick as last told (a [`Input::Tick`], or the robot's sensors on another host).
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Some restart is under way (killed, due, or timed): the loop then watches the frames.
    pub fn restarting(&self) -> bool {
        self.members
            .iter()
            .any(|m| m.restarting.is_some() || m.killed.is_some() || m.restart_due.is_some())
    }

    /// How long the loop may wait at `now`: until the next restart is due, soon when a killed
    /// child awaits reaping, and at most [`LOOP_PERIOD`].
    pub fn next_wait(&self, now: Instant) -> Duration {
        self.members
            .iter()
            .filter_map(|m| {
                if m.killed.is_some() || (m.standby && m.restart_due.is_some()) {
                    // A fresh standby waits for its promoted predecessor's first frame (which
                    // wakes the loop), at most this long each time.
                    Some(REAP_POLL)
                } else {
                    m.restart_due.map(|due| due.saturating_duration_since(now))
                }
            })
            .fold(LOOP_PERIOD, Duration::min)
    }

    /// Whether `member` awaits its new generation's first frame (so the shell reads its slot).
    pub fn awaits_first_frame(&self, member: usize) -> bool {
        let m = &self.members[member];
        m.alive && m.killed.is_none() && m.restarting.is_some_and(|r| r.first_frame_tick.is_none())
    }

    /// Takes what the shell saw at `now`; the actions go into `out`, in order.
    pub fn on(&mut self, input: Input<'_>, now: Instant, out: &mut Vec<Action>) {
        match input {
            Input::Terminating => self.terminating = true,
            Input::Interrupted => out.push(Action::EndRun(End::Interrupted)),
            Input::Exited { member, exit } => self.exited(member, exit, now, out),
            Input::Started { member, pid } => self.started(member, pid, now, out),
            Input::Heard { member, state } => {
                let m = &mut self.members[member];
                m.liveness.heard(now);
                m.reported = Some(state);
            }
            Input::Event { tick, goal } => {
                let Some(admitted) = self.gate.admit(tick) else {
                    return;
                };
                out.push(Action::HandleEvent {
                    previous_state_in_force: admitted.previous_state_in_force,
                });
                if goal {
                    out.push(Action::EndRun(End::Goal));
                }
            }
            Input::RestartRequested { name, request_id } => {
                self.restart_requested(name, request_id, now, out)
            }
            Input::StopRequested { request_id } => {
                out.push(reply(request_id, ReplyOutcome::Stopping));
                out.push(Action::EndRun(End::Stopped));
            }
            Input::Frame {
                member,
                generation,
                tick,
            } => {
                let m = &mut self.members[member];
                if let Some(r) = &mut m.restarting
                    && generation == m.generation
                    && r.first_frame_tick.is_none()
                {
                    r.first_frame_tick = Some(tick);
                    out.push(Action::FirstFrame { member });
                }
            }
            Input::Command { tick, generation } => self.command(tick, generation, out),
            Input::RobotHeard { tick } => {
                self.robot_heard = Some(now);
                self.tick = tick;
            }
            Input::RunEndAnnounced => out.push(Action::EndRun(End::RunEnded)),
            Input::Tick { tick } => self.turn(tick, now, out),
        }
    }

    /// A child ended: judge its death by its policy; a dead primary's standby may take over.
    fn exited(&mut self, member: usize, exit: Exit, now: Instant, out: &mut Vec<Action>) {
        let m = &mut self.members[member];
        m.alive = false;
        let reason = m.killed.take();
        if self.terminating {
            // The run is ending (Ctrl-C reaches the whole process group): no restart.
            return;
        }
        let death = Death {
            kind: m.config.kind,
            policy: m.config.policy,
            exit,
            reason,
            at: now,
        };
        match death::judge(&death, &mut m.config.window) {
            Verdict::EndRun(cause) => {
                out.push(Action::EndRun(End::Died {
                    member,
                    cause,
                    reason,
                }));
                return;
            }
            Verdict::StayDown { deaths } => {
                m.restart_due = None;
                m.restarting = None;
                out.push(Action::StayDown { member, deaths });
            }
            Verdict::RestartAt(due) => {
                m.restart_due = Some(due);
                if m.standby {
                    // A standby comes back at once, whatever the backoff: it replays the log;
                    // its restart is nobody's outage.
                    m.restart_due = Some(now);
                    m.restarting = None;
                } else if m.restarting.is_none() {
                    m.restarting = Some(Restarting::new(now));
                    out.push(Action::RestartUnderWay { member });
                }
            }
        }
        m.reported = None;
        out.push(Action::GenerationEnded { member });
        if !m.standby && m.config.has_standby {
            self.take_over(member, now, out);
        }
    }

    /// The primary `i` has died and been reaped (so it can no longer write its input log): if
    /// its standby (a later record) is up and following, promote it at once and start a fresh
    /// standby behind it; else the primary restarts as usual, replaying the log, and a standby
    /// whose generation it overtakes is restarted above it.
    fn take_over(&mut self, i: usize, now: Instant, out: &mut Vec<Action>) {
        let name = &self.members[i].config.name;
        let Some(j) = (i + 1..self.members.len())
            .find(|&j| self.members[j].standby && &self.members[j].config.name == name)
        else {
            return;
        };
        let standby = &self.members[j];
        let view = StandbyView {
            alive: standby.alive,
            being_killed: standby.killed.is_some(),
            ready: standby.reported == Some(Reported::Ready),
        };
        match on_primary_death(view) {
            Takeover::Promote => {}
            Takeover::KillOvertakenStandby => {
                self.kill(j, KillReason::Overtaken, now, out);
                return;
            }
            Takeover::PrimaryRestarts => return,
        }
        self.members.swap(i, j);
        let (head, tail) = self.members.split_at_mut(j);
        let (promoted, dead) = (&mut head[i], &mut tail[0]);
        promoted.standby = false;
        promoted.restarts = dead.restarts;
        promoted.watchdog_restarts = dead.watchdog_restarts;
        promoted.failovers = dead.failovers + 1;
        promoted.config.window = dead.config.window.clone();
        promoted.liveness.carry_record_of(&dead.liveness);
        promoted.restarting = dead.restarting.take().map(|r| Restarting {
            announced: true,
            failover: true,
            ..r
        });
        promoted.reply_to = dead.reply_to.take();
        // The dead record becomes the fresh standby's, started at once above the promoted one.
        dead.standby = true;
        dead.restart_due = Some(now);
        dead.generation = promoted.generation;
        dead.failovers = 0;
        out.push(Action::Promote {
            primary: i,
            standby: j,
        });
        out.push(Action::AnnounceRestart {
            member: i,
            generation: promoted.generation,
            tick: 0,
        });
        if let Some((request_id, old_pid)) = promoted.reply_to.take() {
            out.push(Action::Reply {
                request_id,
                outcome: ReplyOutcome::Restarted,
                old_pid,
                new_pid: promoted.pid,
                generation: promoted.generation,
            });
        }
    }

    /// Kills `member` if it runs, and starts timing its restart (a standby's is not timed).
    fn kill(&mut self, member: usize, reason: KillReason, now: Instant, out: &mut Vec<Action>) {
        let m = &mut self.members[member];
        if !m.alive {
            return;
        }
        m.killed = Some(reason);
        out.push(Action::Kill { member, reason });
        if !m.standby {
            m.restarting = Some(Restarting::new(now));
            out.push(Action::RestartUnderWay { member });
        }
    }

    /// The generation asked for runs: a restart notice, and the reply a `pfnav restart` awaits.
    fn started(&mut self, member: usize, pid: u32, now: Instant, out: &mut Vec<Action>) {
        let tick = self.tick;
        let m = &mut self.members[member];
        let old_pid = m.pid;
        m.pid = pid;
        m.alive = true;
        m.liveness.restarted(now);
        if m.standby {
            // A standby publishes nothing: no notice (its generation's notice promotes it).
            return;
        }
        m.restarts += 1;
        out.push(Action::AnnounceRestart {
            member,
            generation: m.generation,
            tick,
        });
        if let Some((request_id, _)) = m.reply_to.take() {
            out.push(Action::Reply {
                request_id,
                outcome: ReplyOutcome::Restarted,
                old_pid,
                new_pid: pid,
                generation: m.generation,
            });
        }
    }

    /// Answers `pfnav restart`: kills the named process (its next generation starts at once)
    /// and replies once that has started; refuses an unknown name, a process never restarted,
    /// and one restarting already.
    fn restart_requested(
        &mut self,
        name: &str,
        request_id: u64,
        now: Instant,
        out: &mut Vec<Action>,
    ) {
        let target = self.members.iter().position(|m| m.config.name == name);
        let answer = restart_request(target.map(|i| {
            let m = &self.members[i];
            RestartTarget {
                restartable: m.config.policy != RestartPolicy::Never
                    && m.config.kind != Kind::Driver,
                alive: m.alive,
                being_killed: m.killed.is_some(),
                restart_due: m.restart_due.is_some(),
                replying: m.reply_to.is_some(),
            }
        }));
        let outcome = match answer {
            RestartAnswer::UnknownProcess => ReplyOutcome::UnknownProcess,
            RestartAnswer::NotRestartable => ReplyOutcome::NotRestartable,
            RestartAnswer::Busy => ReplyOutcome::Busy,
            RestartAnswer::Kill => {
                let i = target.expect("a Kill answers a process found");
                let m = &mut self.members[i];
                m.reply_to = Some((request_id, m.pid));
                self.kill(i, KillReason::Operator, now, out);
                return;
            }
        };
        out.push(reply(request_id, outcome));
    }

    /// Follows restarts under way by the latest command: the mission is published again once a
    /// restarted process is ready, and a restart is timed until its new generation's output
    /// is composed.
    fn command(&mut self, tick: u64, generation: u32, out: &mut Vec<Action>) {
        let pace = self.config.pace;
        let mut republish = false;
        for (member, m) in self.members.iter_mut().enumerate() {
            let Some(mut r) = m.restarting else { continue };
            if !m.alive || m.killed.is_some() {
                // Not started again yet.
                continue;
            }
            if !r.announced && m.reported >= Some(Reported::Ready) {
                r.announced = true;
                republish = true;
            }
            let done = if m.config.publishes_potentials {
                match (r.first_frame_tick, pace) {
                    (Some(_), Pace::Lockstep) => true,
                    (Some(frame_tick), Pace::Realtime) => tick >= frame_tick,
                    (None, _) => false,
                }
            } else {
                // The composer: its new generation's first command.
                generation == m.generation
            };
            if done || (r.failover && r.first_frame_tick.is_some()) {
                out.push(Action::RestartTimed {
                    member,
                    since: r.since,
                    failover: r.failover,
                });
                m.restarting = None;
            } else {
                m.restarting = Some(r);
            }
        }
        if republish {
            out.push(Action::PublishMission);
        }
    }

    /// The loop's turn: the robot's silence (another host's part), `--chaos`, the watchdog and
    /// the staleness record, the starts due, the step limit.
    fn turn(&mut self, tick: u64, now: Instant, out: &mut Vec<Action>) {
        self.tick = tick;
        if let Part::Host { robot_silence } = self.config.part
            && self
                .robot_heard
                .is_some_and(|heard| now.saturating_duration_since(heard) > robot_silence)
        {
            out.push(Action::EndRun(End::RobotSilent));
            return;
        }
        for c in 0..self.chaos.len() {
            if !self.chaos[c].1.strikes(tick) {
                continue;
            }
            // A strike that finds its process restarting lets it pass.
            if let Some(i) = self
                .members
                .iter()
                .position(|m| m.config.name == self.chaos[c].0)
                && self.members[i].alive
                && self.members[i].killed.is_none()
                && self.members[i].restarting.is_none()
            {
                self.kill(i, KillReason::Chaos, now, out);
            }
        }
        for i in 0..self.members.len() {
            let m = &mut self.members[i];
            m.liveness.observe(now, m.config.stale_limit);
            if m.alive
                && m.killed.is_none()
                && m.liveness
                    .watchdog_expired(now, m.config.watchdog_limit, m.config.startup_grace)
            {
                m.watchdog_restarts += 1;
                self.kill(i, KillReason::Watchdog, now, out);
            }
        }
        self.start_due(now, out);
        if let Part::Robot { max_steps } = self.config.part
            && tick >= max_steps
        {
            out.push(Action::EndRun(End::StepLimit));
        }
    }

    /// Asks for the next generation of every process whose restart is due.
    fn start_due(&mut self, now: Instant, out: &mut Vec<Action>) {
        for i in 0..self.members.len() {
            let m = &self.members[i];
            if m.restart_due.is_none_or(|due| due > now) {
                continue;
            }
            let name = &m.config.name;
            if m.standby
                && self
                    .members
                    .iter()
                    .any(|q| &q.config.name == name && q.restarting.is_some_and(|r| r.failover))
            {
                // Not before the promoted standby's first frame: starting a process would hold
                // the loop while the takeover is timed.
                continue;
            }
            let generation = next_generation(
                self.members
                    .iter()
                    .filter(|q| &q.config.name == name)
                    .map(|q| q.generation),
            );
            let m = &mut self.members[i];
            m.restart_due = None;
            m.generation = generation;
            out.push(Action::Start {
                member: i,
                generation,
                standby: m.standby,
            });
        }
    }
}

/// A refusal (or `Stopping`) of request `request_id`.
fn reply(request_id: u64, outcome: ReplyOutcome) -> Action {
    Action::Reply {
        request_id,
        outcome,
        old_pid: 0,
        new_pid: 0,
        generation: 0,
    }
}

#[cfg(test)]
mod tests;
