//! Experiments after the paper's section 6: many seeded trials per method, their statistics
//! (Table 5: Ave., SD, min, max; Welch's t-test) and reports (terminal, Markdown, CSV, JSON, SVG).
pub mod report;
pub mod runner;
pub mod stats;
