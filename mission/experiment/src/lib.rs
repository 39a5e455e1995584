//! Experiments after the paper's section 6: many seeded trials per method, their statistics
//! (Table 5: Ave., SD, min, max; Welch's t-test) and reports (terminal, Markdown, CSV, JSON, SVG).
//! Trials run on threads through the in-process engine only: no process, no iceoryx2, no clock,
//! so a trial's result depends on its scenario, method and seed alone and every report can be
//! made again; reports are returned as text, and writing them is the caller's job.
pub mod report;
pub mod runner;
pub mod stats;
