//! Experiments after the paper's section 6: many seeded trials per method, their statistics
//! (Table 5: Ave., SD, min, max; Welch's t-test) and reports (terminal, Markdown, CSV, JSON, SVG);
//! the same trials under a noise level of one's own, and swept from no noise to that level.
//! Trials run on threads through the in-process engine only: no process, no iceoryx2, no clock,
//! so a trial's result depends on its scenario, noise, method and seed alone and every report can
//! be made again; reports are returned as text, and writing them is the caller's job.
pub mod noise;
pub mod report;
pub mod runner;
pub mod stats;
pub mod sweep;
