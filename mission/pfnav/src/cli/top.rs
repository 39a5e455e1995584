//! `pfnav top [RUN]`: a live terminal view of one run, redrawn four times a second: its
//! processes and their health, the tick rate, deadline misses, restarts, the mission state and
//! leg, the command (v, ω) and each module's PF over the directions as bars, from the frames the
//! run publishes (status, composed ticks, module control). q, Esc or Ctrl-C quits; the terminal
//! is restored on every exit, a panic included (`ratatui::init` installs that hook).
//!
//! The drawing is a pure function of a [`RunSnapshot`] ([`draw`]), tested on ratatui's
//! `TestBackend`.

use anyhow::{Context, bail};
use launch::introspect::{self, ModulePf, Observer, RunSnapshot};
use ratatui::Frame;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use ratatui::layout::{Constraint, Layout};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Row, Table};
use std::io::IsTerminal;
use std::process::ExitCode;
use std::time::Duration;

/// Arguments of `pfnav top`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Example: pfnav top (the only run going), pfnav top ID\n\nKeys: q, Esc or Ctrl-C quits. The view ends by itself when the run ends."
)]
pub struct TopArgs {
    /// The run to watch (as printed by `pfnav run` and `pfnav ps`); default: the only run going.
    pub run: Option<String>,
}

/// How often the view is redrawn.
const REFRESH: Duration = Duration::from_millis(250);

/// Runs `pfnav top`.
pub fn run(args: TopArgs) -> anyhow::Result<ExitCode> {
    let run = introspect::choose(args.run.as_deref())?;
    if !std::io::stdout().is_terminal() {
        bail!(
            "pfnav top draws on a terminal and stdout is not one; `pfnav ps` prints the same figures"
        );
    }
    let mut observer = Observer::open(&run)?;
    let mut terminal = match ratatui::try_init() {
        Ok(terminal) => terminal,
        Err(error) => {
            // Raw mode may be on already: give the terminal back before saying why.
            ratatui::restore();
            return Err(error).context("setting up the terminal");
        }
    };
    let result = watch(&mut terminal, &mut observer);
    ratatui::restore();
    if result? {
        eprintln!("pfnav: run {run} has ended");
    }
    Ok(ExitCode::SUCCESS)
}

/// Draws until a key says quit (false) or the run ends (true).
fn watch(terminal: &mut ratatui::DefaultTerminal, observer: &mut Observer) -> anyhow::Result<bool> {
    let mut checked = std::time::Instant::now();
    loop {
        observer.poll();
        let snapshot = observer.snapshot()?;
        terminal.draw(|frame| draw(frame, &snapshot))?;
        if event::poll(REFRESH)?
            && let Event::Key(key) = event::read()?
            && key.kind == KeyEventKind::Press
        {
            let ctrl_c =
                key.code == KeyCode::Char('c') && key.modifiers.contains(KeyModifiers::CONTROL);
            if ctrl_c || matches!(key.code, KeyCode::Char('q') | KeyCode::Esc) {
                return Ok(false);
            }
        }
        if observer.node().termination_requested() {
            return Ok(false);
        }
        if observer.ended() {
            return Ok(true);
        }
        if checked.elapsed() >= Duration::from_secs(1) {
            checked = std::time::Instant::now();
            if !launch::runs::live_runs().contains(observer.run()) {
                return Ok(true);
            }
        }
    }
}

/// A bar for a PF value in [-1, 1]: `half` cells each side of a centre mark, restraint to the
/// left, priority to the right.
pub fn bar(value: f64, half: usize) -> String {
    let cells = ((value.abs().min(1.0) * half as f64).round() as usize).min(half);
    let (left, right) = if value < 0.0 { (cells, 0) } else { (0, cells) };
    format!(
        "{}{}│{}{}",
        " ".repeat(half - left),
        "█".repeat(left),
        "█".repeat(right),
        " ".repeat(half - right)
    )
}

fn state_style(state: &str) -> Style {
    match state {
        "running" | "alive" => Style::new().fg(Color::Green),
        "silent" | "failed" => Style::new().fg(Color::Red),
        _ => Style::new().fg(Color::Yellow),
    }
}

fn module_lines(module: &ModulePf) -> Vec<Line<'static>> {
    module
        .pf
        .iter()
        .zip(&module.directions_deg)
        .map(|(value, deg)| {
            Line::from(vec![
                Span::raw(format!("{deg:>5.0}° ")),
                Span::styled(
                    bar(*value, 8),
                    Style::new().fg(if *value < 0.0 {
                        Color::Red
                    } else {
                        Color::Cyan
                    }),
                ),
                Span::raw(format!(" {value:+.2}")),
            ])
        })
        .collect()
}

/// Draws `s` on `frame`: a head (run, mission, tick rate, command), the processes, and each
/// module's PF as bars.
pub fn draw(frame: &mut Frame, s: &RunSnapshot) {
    let rows = s.processes.len() as u16;
    let [head, processes, pfs, keys] = Layout::vertical([
        Constraint::Length(4),
        Constraint::Length(rows + 3),
        Constraint::Min(4),
        Constraint::Length(1),
    ])
    .areas(frame.area());

    let misses: u64 = s.processes.iter().map(|p| p.deadline_misses).sum();
    let restarts: u32 = s.processes.iter().map(|p| p.restarts).sum();
    let leg = s
        .mission
        .leg
        .as_ref()
        .map_or("-".to_owned(), |(from, to)| format!("{from}→{to}"));
    let head_text = vec![
        Line::from(format!(
            "state {}   leg {leg}   tick {}   {}{}",
            s.mission.state.unwrap_or("-"),
            s.mission.tick.map_or("-".to_owned(), |t| t.to_string()),
            s.tick_rate_hz
                .map_or("- ticks/s".to_owned(), |hz| format!("{hz:.1} ticks/s")),
            if s.mission.finished {
                "   FINISHED"
            } else {
                ""
            }
        )),
        Line::from(format!(
            "command v {} cm/s  ω {} rad/s   active {}   misses {misses}   restarts {restarts}",
            s.v_cm_s.map_or("-".to_owned(), |v| format!("{v:.1}")),
            s.omega_rad_s.map_or("-".to_owned(), |w| format!("{w:+.2}")),
            if s.mission.active.is_empty() {
                "-".to_owned()
            } else {
                s.mission.active.join(", ")
            },
        )),
    ];
    frame.render_widget(
        Paragraph::new(head_text)
            .block(Block::bordered().title(format!(" pfnav top: run {} ", s.run))),
        head,
    );

    let table_rows = s.processes.iter().map(|p| {
        Row::new(vec![
            Span::raw(p.name.clone()),
            Span::raw(p.pid.to_string()),
            Span::raw(p.generation.to_string()),
            Span::styled(p.state.clone(), state_style(&p.state)),
            Span::raw(p.ticks.to_string()),
            Span::raw(p.deadline_misses.to_string()),
            Span::raw(format!("{:.2} ms", p.max_lateness_ms)),
            Span::raw(p.faults.to_string()),
            Span::raw(
                p.last_report_ms
                    .map_or("-".to_owned(), |ms| format!("{ms:.0} ms")),
            ),
        ])
    });
    let widths = [
        Constraint::Length(11),
        Constraint::Length(8),
        Constraint::Length(4),
        Constraint::Length(9),
        Constraint::Length(8),
        Constraint::Length(7),
        Constraint::Length(11),
        Constraint::Length(7),
        Constraint::Length(12),
    ];
    frame.render_widget(
        Table::new(table_rows, widths)
            .header(Row::new(vec![
                "process",
                "pid",
                "gen",
                "state",
                "ticks",
                "misses",
                "worst late",
                "faults",
                "last report",
            ]))
            .block(Block::bordered().title(" processes ")),
        processes,
    );

    if s.modules.is_empty() {
        frame.render_widget(
            Paragraph::new("no composed tick seen yet").block(Block::bordered().title(" PF ")),
            pfs,
        );
    } else {
        let columns = Layout::horizontal(
            s.modules
                .iter()
                .map(|_| Constraint::Ratio(1, s.modules.len() as u32)),
        )
        .split(pfs);
        for (module, area) in s.modules.iter().zip(columns.iter()) {
            let title = format!(
                " {} PF{} ",
                module.name,
                if module.active { "" } else { " (inactive)" }
            );
            frame.render_widget(
                Paragraph::new(module_lines(module)).block(Block::bordered().title(title)),
                *area,
            );
        }
    }
    frame.render_widget(Paragraph::new("q quit"), keys);
}

#[cfg(test)]
mod tests {
    use super::*;
    use launch::introspect::{MissionView, ProcessRow};
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;

    fn row(name: &str, pid: u32, state: &str) -> ProcessRow {
        ProcessRow {
            name: name.to_owned(),
            node: format!("{name}-0"),
            pid,
            generation: 0,
            restarts: 0,
            state: state.to_owned(),
            ticks: 120,
            deadline_misses: 1,
            max_lateness_ms: 2.5,
            faults: 0,
            tick: 119,
            last_report_ms: Some(40.0),
        }
    }

    fn snapshot() -> RunSnapshot {
        RunSnapshot {
            run: "4242-abc".to_owned(),
            supervisor_pid: Some(4242),
            processes: vec![
                row("supervisor", 4242, "alive"),
                row("driver", 4300, "running"),
                row("avoid", 4301, "silent"),
                row("composer", 4304, "running"),
            ],
            mission: MissionView {
                state: Some("Next LM"),
                leg: Some(("S".to_owned(), "1".to_owned())),
                tick: Some(119),
                finished: false,
                active: vec!["avoid", "compass", "mapnavi"],
            },
            v_cm_s: Some(21.5),
            omega_rad_s: Some(-0.12),
            tick_rate_hz: Some(19.9),
            modules: vec![ModulePf {
                name: "avoid",
                active: true,
                pf: vec![-1.0, -0.5, 0.0, 0.5, 1.0, 0.5, 0.0, -0.5],
                directions_deg: (0..8).map(|i| -180.0 + 45.0 * i as f64).collect(),
            }],
        }
    }

    /// The buffer's text, one string per row.
    fn rows_of(snapshot: &RunSnapshot, width: u16, height: u16) -> Vec<String> {
        let mut terminal = Terminal::new(TestBackend::new(width, height)).unwrap();
        terminal.draw(|frame| draw(frame, snapshot)).unwrap();
        let buffer = terminal.backend().buffer().clone();
        (0..height)
            .map(|y| {
                (0..width)
                    .map(|x| buffer[(x, y)].symbol().to_owned())
                    .collect()
            })
            .collect()
    }

    #[test]
    fn the_view_shows_the_processes_the_mission_the_command_and_the_pf_bars() {
        let rows = rows_of(&snapshot(), 110, 30);
        let text = rows.join("\n");
        for (name, pid) in [
            ("supervisor", "4242"),
            ("driver", "4300"),
            ("avoid", "4301"),
            ("composer", "4304"),
        ] {
            assert!(
                rows.iter().any(|r| r.contains(name) && r.contains(pid)),
                "{name} missing:\n{text}"
            );
        }
        assert!(text.contains("state Next LM"), "{text}");
        assert!(text.contains("leg S→1"), "{text}");
        assert!(text.contains("19.9 ticks/s"), "{text}");
        assert!(
            text.contains("command v 21.5 cm/s  ω -0.12 rad/s"),
            "{text}"
        );
        assert!(text.contains("silent"), "{text}");
        // Direction 4 (0°, the front) is the full bar to the right; direction 0 full to the left.
        let front = rows
            .iter()
            .find(|r| r.contains("    0° "))
            .expect("the front's row");
        assert!(front.contains("│████████ +1.00"), "{front}");
        let back = rows
            .iter()
            .find(|r| r.contains(" -180° "))
            .expect("the back's row");
        assert!(back.contains("████████│"), "{back}");
        assert!(back.contains("-1.00"), "{back}");
    }

    #[test]
    fn before_any_composed_tick_the_view_says_so() {
        let mut s = snapshot();
        s.modules.clear();
        s.mission = MissionView::default();
        let text = rows_of(&s, 100, 24).join("\n");
        assert!(text.contains("no composed tick seen yet"), "{text}");
        assert!(text.contains("state -"), "{text}");
    }

    #[test]
    fn bars_grow_from_the_centre_and_stay_inside_their_cells() {
        assert_eq!(bar(0.0, 4), "    │    ");
        assert_eq!(bar(0.5, 4), "    │██  ");
        assert_eq!(bar(-0.25, 4), "   █│    ");
        assert_eq!(bar(7.0, 4), "    │████");
        assert_eq!(bar(-1.0, 4).chars().count(), 9);
    }
}
