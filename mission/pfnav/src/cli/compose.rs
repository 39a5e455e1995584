//! `pfnav compose`: composes module PFs and TFs given by hand and shows every stage (F, F̄, F*,
//! G*, θ, φ, v, ω), as an aligned table or as JSON. A calculator for the paper's Tables 2-4 and
//! for checking a module's output by eye.

use clap::ValueEnum;
use composer::{AngleMean, ComposerConfig, Composition, Defuzz, Method, ModuleInput, compose};
use frames::{DirectionGrid, GridError, MAX_MODULES, ModuleId};
use serde::Serialize;
use std::fmt::Write as _;
use std::process::ExitCode;

/// Arguments of `pfnav compose`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = AFTER_HELP)]
pub struct ComposeArgs {
    /// How the modules' activations (the positive parts of their PFs) are combined.
    #[arg(long, value_enum, default_value_t = MethodArg::Pf)]
    pub method: MethodArg,

    /// How the direction θ is read off the composed function F*.
    #[arg(long, value_enum, default_value_t = DefuzzArg::Badd)]
    pub defuzz: DefuzzArg,

    /// BADD's exponent λ (dimensionless, 0 to 100, the bound of a scenario's `composer.lambda`):
    /// the larger, the more the maximum of F* dominates. The paper uses 20. Ignored by mom.
    #[arg(long, default_value_t = Defuzz::PAPER_LAMBDA, value_name = "λ", allow_negative_numbers = true)]
    pub lambda: f64,

    /// How the weighted directions are averaged into θ.
    #[arg(long, value_enum, default_value_t = MeanArg::Linear)]
    pub mean: MeanArg,

    /// One module's potential function: N comma-separated values in [-1, 1], in grid order from
    /// -π (straight behind) clockwise, N even in 4..=64. Positive = wish (priority), ≤ 0 =
    /// restraint with ratio 1 - |f|, -1 forbids. Give one --pf per module; module #1 is the top
    /// SA layer (Avoid), #2 Compass, #3 MapNavi.
    #[arg(
        long = "pf",
        value_name = "V,V,...",
        required = true,
        allow_hyphen_values = true
    )]
    pub pf: Vec<String>,

    /// One module's transform function: N comma-separated safe distances, 0 to 1000 cm (the
    /// bound of a scenario's module distances), grid order as for --pf. Give none, or exactly one per --pf. Without --tf there is no speed cap: G*
    /// and φ are reported as none (null in JSON) and v = 0.
    #[arg(long = "tf", value_name = "V,V,...", allow_hyphen_values = true)]
    pub tf: Vec<String>,

    /// SA only: module K (1-based, in --pf order) claims control. Repeatable. Without a claim
    /// the lowest layer (the last --pf) decides.
    #[arg(long = "claim", value_name = "K")]
    pub claim: Vec<usize>,

    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

const AFTER_HELP: &str = "\
Angles are radians relative to the robot's front, clockwise-positive (negative = left). The grid
of N directions is θ_i = -π + 2πi/N; the paper's robot has N = 8: -π, -3π/4, ..., 3π/4.

Stages: F = combined activation, F̄ = Π(1 - δ-(f)) restraint, F* = F·F̄, G* = min over TFs,
θ = defuzzified F*, φ = G* at θ (linear between grid directions), v = K_v·φ (K_v = 0.5/s,
at most 30 cm/s), ω = K_ω·θ (K_ω = 1.5/s, at most 2 rad/s). When F* is 0 everywhere nothing is
admissible: v = 0 and θ is the side to rotate toward (±π/2), or 0 when nothing is wished.

JSON keys: directions, activation, restraint, composed, speed_cap (null without --tf), theta,
phi (null without --tf), plus method, defuzz, lambda, mean, admissible, v_cm_s, omega_rad_s and
decided_by (SA: the 1-based module number).

Example (the paper's Tables 2-3; θ ≈ -0.615):
  pfnav compose --pf=0,-1,-1,0.8,-1,0.6,0.5,0 --pf=0,0,0,0.2,0.5,1,0.5,0.2 \\
      --pf=0,0.2,0.5,1,0.5,0.2,0,0 --tf=0,0,9,40,20,64,25,0 --tf=0,0,5,75,100,75,5,0 \\
      --tf=0,0,3,53,70,53,3,0";

/// `--method`: how activations combine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// The paper's potential function: activations summed (Eq. 7).
    Pf,
    /// PMF, fuzzy algebraic sum a + b - ab (the paper's PMF baseline).
    Pmf,
    /// PMF, fuzzy logical OR: max(a, b).
    PmfOr,
    /// PMF, limiting sum: min(1, a + b).
    PmfLimit,
    /// Subsumption: the highest claiming layer (see --claim) decides alone.
    Sa,
}

impl From<MethodArg> for Method {
    fn from(method: MethodArg) -> Self {
        match method {
            MethodArg::Pf => Self::Pf,
            MethodArg::Pmf => Self::PmfAlgebraic,
            MethodArg::PmfOr => Self::PmfOr,
            MethodArg::PmfLimit => Self::PmfLimit,
            MethodArg::Sa => Self::Subsumption,
        }
    }
}

/// `--defuzz`: how θ is read off F*.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DefuzzArg {
    /// Basic defuzzification distribution, Σ F*^λ θ / Σ F*^λ (Eq. 10).
    Badd,
    /// Mean of maxima: the mean of the directions where F* is largest.
    Mom,
}

/// `--mean`: how directions are averaged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MeanArg {
    /// The paper's arithmetic mean of the angles.
    Linear,
    /// The direction of the weighted sum of unit vectors (respects the wrap at ±π).
    Circular,
}

impl From<MeanArg> for AngleMean {
    fn from(mean: MeanArg) -> Self {
        match mean {
            MeanArg::Linear => Self::Linear,
            MeanArg::Circular => Self::Circular,
        }
    }
}

/// Why the arguments of `pfnav compose` were refused. Modules and values are numbered from 1.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum ComposeArgsError {
    /// A list entry that does not parse as a number.
    #[error("{arg} #{module}, value {position}: {text:?} is not a number")]
    NotANumber {
        /// `--pf` or `--tf`.
        arg: &'static str,
        /// Which occurrence of the argument.
        module: usize,
        /// Which value in its list.
        position: usize,
        /// The text given.
        text: String,
    },
    /// A PF value outside [-1, 1] (or NaN).
    #[error("--pf #{module}, value {position}: {value} is outside [-1, 1]")]
    PfOutOfRange {
        /// Which --pf.
        module: usize,
        /// Which value in its list.
        position: usize,
        /// The value given.
        value: f64,
    },
    /// A TF value outside the bound of a module's distance in a scenario
    /// ([`map::bounds::PARAM_DISTANCE_CM`], which bounds every `tf_cm` row and so every TF a
    /// module sends), refused in the scenario loader's form.
    #[error("--tf #{module}, value {position} {problem}")]
    TfOutOfRange {
        /// Which --tf.
        module: usize,
        /// Which value in its list.
        position: usize,
        /// What is wrong with it, as [`map::bounds::Bound::check`] says it.
        problem: String,
    },
    /// A list whose length is not a supported grid size.
    #[error("{arg} #{module}: {source}")]
    UnsupportedGrid {
        /// `--pf` or `--tf`.
        arg: &'static str,
        /// Which occurrence.
        module: usize,
        /// The grid's refusal.
        source: GridError,
    },
    /// A list of another length than the first --pf.
    #[error(
        "{arg} #{module} has {got} values but --pf #1 has {expected}: every list needs one value per direction"
    )]
    LengthMismatch {
        /// `--pf` or `--tf`.
        arg: &'static str,
        /// Which occurrence.
        module: usize,
        /// Its length.
        got: usize,
        /// The first --pf's length.
        expected: usize,
    },
    /// More modules than a frame's mask and gain table hold.
    #[error("--pf given {count} times: at most {MAX_MODULES} modules can be composed")]
    TooManyModules {
        /// How many --pf were given.
        count: usize,
    },
    /// --tf given, but not once per --pf.
    #[error("--tf given {tf} times but --pf {pf} times: give one --tf per module, or none")]
    TfCount {
        /// How many --pf.
        pf: usize,
        /// How many --tf.
        tf: usize,
    },
    /// A --claim naming no module.
    #[error("--claim {claim}: modules are numbered 1 to {modules}, in --pf order")]
    ClaimOutOfRange {
        /// The number given.
        claim: usize,
        /// How many modules there are.
        modules: usize,
    },
    /// A λ outside the bound a scenario's `composer.lambda` has ([`map::bounds::LAMBDA`]),
    /// refused in the scenario loader's form: the option, the value, the bound.
    #[error("--lambda {problem}")]
    Lambda {
        /// What is wrong with it, as [`map::bounds::Bound::check`] says it.
        problem: String,
    },
}

/// Validated arguments: the configuration, the grid and one row per module.
#[derive(Clone, Debug, PartialEq)]
pub struct ComposeRequest {
    /// Method, defuzzifier and the default speed law.
    pub config: ComposerConfig,
    /// The grid the lists are on.
    pub grid: DirectionGrid,
    /// One PF per module.
    pub pf: Vec<Vec<f64>>,
    /// One TF per module, or none at all.
    pub tf: Vec<Vec<f64>>,
    /// Per module: whether it claims control (SA).
    pub claims: Vec<bool>,
}

impl ComposeRequest {
    /// Validates `args`: every value a number in range, every list of one supported length,
    /// one --tf per --pf or none, claims naming modules, λ within the bound a scenario's
    /// `composer.lambda` has (the calculator accepts what a run accepts, and nothing else).
    pub fn from_args(args: &ComposeArgs) -> Result<Self, ComposeArgsError> {
        map::bounds::LAMBDA
            .check(args.lambda)
            .map_err(|problem| ComposeArgsError::Lambda { problem })?;
        if args.pf.len() > MAX_MODULES {
            return Err(ComposeArgsError::TooManyModules {
                count: args.pf.len(),
            });
        }
        if !args.tf.is_empty() && args.tf.len() != args.pf.len() {
            return Err(ComposeArgsError::TfCount {
                pf: args.pf.len(),
                tf: args.tf.len(),
            });
        }
        let pf = parse_lists("--pf", &args.pf)?;
        let tf = parse_lists("--tf", &args.tf)?;
        let expected = pf.first().map_or(0, Vec::len);
        let grid =
            DirectionGrid::new(expected).map_err(|source| ComposeArgsError::UnsupportedGrid {
                arg: "--pf",
                module: 1,
                source,
            })?;
        for (arg, lists) in [("--pf", &pf), ("--tf", &tf)] {
            for (k, list) in lists.iter().enumerate() {
                if list.len() != expected {
                    return Err(ComposeArgsError::LengthMismatch {
                        arg,
                        module: k + 1,
                        got: list.len(),
                        expected,
                    });
                }
            }
        }
        for (k, list) in pf.iter().enumerate() {
            if let Some((i, &value)) = list
                .iter()
                .enumerate()
                .find(|(_, v)| !(-1.0..=1.0).contains(*v))
            {
                return Err(ComposeArgsError::PfOutOfRange {
                    module: k + 1,
                    position: i + 1,
                    value,
                });
            }
        }
        for (k, list) in tf.iter().enumerate() {
            for (i, &value) in list.iter().enumerate() {
                map::bounds::PARAM_DISTANCE_CM
                    .check(value)
                    .map_err(|problem| ComposeArgsError::TfOutOfRange {
                        module: k + 1,
                        position: i + 1,
                        problem,
                    })?;
            }
        }
        let mut claims = vec![false; pf.len()];
        for &claim in &args.claim {
            match claim.checked_sub(1).and_then(|k| claims.get_mut(k)) {
                Some(slot) => *slot = true,
                None => {
                    return Err(ComposeArgsError::ClaimOutOfRange {
                        claim,
                        modules: pf.len(),
                    });
                }
            }
        }
        let defuzz = match args.defuzz {
            DefuzzArg::Badd => Defuzz::Badd {
                lambda: args.lambda,
            },
            DefuzzArg::Mom => Defuzz::Mom,
        };
        let config = ComposerConfig {
            method: args.method.into(),
            defuzz,
            mean: args.mean.into(),
            ..ComposerConfig::DEFAULT
        };
        Ok(Self {
            config,
            grid,
            pf,
            tf,
            claims,
        })
    }

    /// Composes the rows: module k is `ModuleId(k)` (so #1 is the top SA layer), gain 1.
    pub fn compose(&self) -> Composition {
        let inputs = self.pf.iter().enumerate().map(|(k, pf)| {
            let input = ModuleInput::new(ModuleId(k as u8), pf).with_claim(self.claims[k]);
            match self.tf.get(k) {
                Some(tf) => input.with_tf(tf),
                None => input,
            }
        });
        let mut out = Composition::new();
        compose(&self.config, self.grid, inputs, &mut out);
        out
    }
}

/// Parses each comma-separated list of `arg`.
fn parse_lists(arg: &'static str, lists: &[String]) -> Result<Vec<Vec<f64>>, ComposeArgsError> {
    lists
        .iter()
        .enumerate()
        .map(|(k, list)| {
            if list.trim().is_empty() {
                return Ok(Vec::new());
            }
            list.split(',')
                .enumerate()
                .map(|(i, text)| {
                    text.trim()
                        .parse::<f64>()
                        .map_err(|_| ComposeArgsError::NotANumber {
                            arg,
                            module: k + 1,
                            position: i + 1,
                            text: text.to_owned(),
                        })
                })
                .collect()
        })
        .collect()
}

/// The JSON form of a composition: arrays in grid order, angles in radians, TF values in the
/// TF's unit (cm).
#[derive(Debug, Serialize)]
struct JsonReport {
    directions: Vec<f64>,
    activation: Vec<f64>,
    restraint: Vec<f64>,
    composed: Vec<f64>,
    speed_cap: Option<Vec<f64>>,
    theta: f64,
    phi: Option<f64>,
    admissible: bool,
    v_cm_s: f64,
    omega_rad_s: f64,
    decided_by: Option<usize>,
    method: &'static str,
    defuzz: &'static str,
    lambda: Option<f64>,
    mean: &'static str,
}

/// The composition as one JSON object on one line, keys in the documented order (see `--help`).
pub fn render_json(request: &ComposeRequest, out: &Composition) -> String {
    let config = &request.config;
    let report = JsonReport {
        method: config.method.name(),
        defuzz: config.defuzz.name(),
        lambda: match config.defuzz {
            Defuzz::Badd { lambda } => Some(lambda),
            Defuzz::Mom => None,
        },
        mean: config.mean.name(),
        directions: request.grid.angles().collect(),
        activation: out.activation().to_vec(),
        restraint: out.restraint().to_vec(),
        composed: out.composed().to_vec(),
        speed_cap: out.speed_cap().map(<[f64]>::to_vec),
        theta: out.theta_rad(),
        phi: out.phi(),
        admissible: out.admissible(),
        v_cm_s: out.v_cm_s(),
        omega_rad_s: out.omega_rad_s(),
        decided_by: out.decided_by().map(|m| m.index() + 1),
    };
    serde_json::to_string(&report).expect("a report of numbers and strings always serialises")
}

/// The composition as an aligned table, one line per direction, then θ, φ, v and ω.
pub fn render_table(request: &ComposeRequest, out: &Composition) -> String {
    let config = &request.config;
    let grid = request.grid;
    let m = request.pf.len();
    let mut text = String::new();
    let defuzz = match config.defuzz {
        Defuzz::Badd { lambda } => format!("badd (λ = {lambda})"),
        Defuzz::Mom => "mom".to_owned(),
    };
    let _ = writeln!(
        text,
        "method {}, defuzz {defuzz}, {} mean, {} directions, {m} module{}",
        config.method,
        config.mean,
        grid.len(),
        if m == 1 { "" } else { "s" }
    );
    let _ = writeln!(text);

    let mut header = format!("{:>8} {:>7} |", "θ [rad]", "θ");
    for k in 1..=m {
        let _ = write!(header, " {:>6}", format!("f{k}"));
    }
    // "F̄" is two chars (F and a combining macron) but one column wide: pad it to 7 chars.
    let _ = write!(header, " | {:>7} {:>7} {:>7}", "F", "F̄", "F*");
    if !request.tf.is_empty() {
        let _ = write!(header, " |");
        for k in 1..=m {
            let _ = write!(header, " {:>6}", format!("g{k}"));
        }
        let _ = write!(header, " | {:>7}", "G*");
    }
    let _ = writeln!(text, "{}", header.trim_end());
    let columns = header
        .chars()
        .filter(|c| !('\u{300}'..='\u{36f}').contains(c))
        .count();
    let _ = writeln!(text, "{}", "-".repeat(columns));

    for i in 0..grid.len() {
        let mut line = format!("{:>8.3} {:>7} |", grid.angle(i), pi_fraction(i, grid.len()));
        for pf in &request.pf {
            let _ = write!(line, " {:>6.2}", pf[i]);
        }
        let _ = write!(
            line,
            " | {:>7.3} {:>6.3} {:>7.3}",
            out.activation()[i],
            out.restraint()[i],
            out.composed()[i]
        );
        if let Some(cap) = out.speed_cap() {
            let _ = write!(line, " |");
            for tf in &request.tf {
                let _ = write!(line, " {:>6}", trim_number(tf[i]));
            }
            let _ = write!(line, " | {:>7}", trim_number(cap[i]));
        }
        let _ = writeln!(text, "{line}");
    }
    let _ = writeln!(text);

    let theta = out.theta_rad();
    let side = match theta {
        t if t < 0.0 => "left",
        t if t > 0.0 => "right",
        _ => "straight ahead",
    };
    if out.admissible() {
        let _ = writeln!(
            text,
            "θ = {theta:.4} rad ({:.2}°, {side})",
            theta.to_degrees()
        );
    } else {
        let _ = writeln!(
            text,
            "no admissible direction (F* = 0 everywhere): stop; rotate toward θ = {theta:.4} rad \
             ({:.2}°, {side})",
            theta.to_degrees()
        );
    }
    if let Some(decider) = out.decided_by() {
        let _ = writeln!(
            text,
            "decided by module #{} alone (SA)",
            decider.index() + 1
        );
    }
    match out.phi() {
        Some(phi) => {
            let _ = writeln!(text, "φ = {phi:.3} (G* at θ, in the TF's unit, cm)");
        }
        None => {
            let _ = writeln!(text, "φ = none (no --tf given: no speed cap, so v = 0)");
        }
    }
    let _ = writeln!(
        text,
        "v = {:.3} cm/s, ω = {:.3} rad/s (K_v = {}/s, K_ω = {}/s, limits {} cm/s, {} rad/s)",
        out.v_cm_s(),
        out.omega_rad_s(),
        config.k_v,
        config.k_omega,
        config.max_speed_cm_s,
        config.max_turn_rad_s
    );
    text
}

/// θ_i of an N-direction grid as a multiple of π: "-π", "-3π/4", "0", "π/4".
fn pi_fraction(index: usize, count: usize) -> String {
    // θ_i = π (2i - N) / N.
    let numerator = 2 * index as i64 - count as i64;
    let denominator = count as i64;
    if numerator == 0 {
        return "0".to_owned();
    }
    let divisor = gcd(numerator.unsigned_abs(), denominator.unsigned_abs()) as i64;
    let (p, q) = (numerator / divisor, denominator / divisor);
    let sign = if p < 0 { "-" } else { "" };
    let coefficient = match p.abs() {
        1 => String::new(),
        a => a.to_string(),
    };
    match q {
        1 => format!("{sign}{coefficient}π"),
        q => format!("{sign}{coefficient}π/{q}"),
    }
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// A TF value without trailing zeros: 40 → "40", 35.5 → "35.5", 1/3 → "0.33".
fn trim_number(value: f64) -> String {
    let text = format!("{value:.2}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    text.to_owned()
}

/// Runs `pfnav compose`.
pub fn run(args: ComposeArgs) -> anyhow::Result<ExitCode> {
    let request = ComposeRequest::from_args(&args)?;
    let out = request.compose();
    if args.json {
        println!("{}", render_json(&request, &out));
    } else {
        print!("{}", render_table(&request, &out));
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{CommandFactory, Parser};

    #[derive(Debug, Parser)]
    struct TestCli {
        #[command(flatten)]
        args: ComposeArgs,
    }

    const PAPER: [&str; 6] = [
        "--pf=0,-1,-1,0.8,-1,0.6,0.5,0",
        "--pf=0,0,0,0.2,0.5,1,0.5,0.2",
        "--pf=0,0.2,0.5,1,0.5,0.2,0,0",
        "--tf=0,0,9,40,20,64,25,0",
        "--tf=0,0,5,75,100,75,5,0",
        "--tf=0,0,3,53,70,53,3,0",
    ];

    fn args(extra: &[&str]) -> ComposeArgs {
        let argv = std::iter::once("compose").chain(extra.iter().copied());
        TestCli::try_parse_from(argv).unwrap().args
    }

    fn request(extra: &[&str]) -> Result<ComposeRequest, ComposeArgsError> {
        ComposeRequest::from_args(&args(extra))
    }

    fn parse(json: &str) -> serde_json::Value {
        serde_json::from_str(json).unwrap()
    }

    fn with_paper<'a>(extra: &[&'a str]) -> Vec<&'a str> {
        extra.iter().copied().chain(PAPER).collect()
    }

    #[test]
    fn the_papers_example_turns_left_to_minus_0_615() {
        let request = request(&with_paper(&["--method", "pf", "--defuzz", "badd"])).unwrap();
        let out = request.compose();
        assert!(
            (out.theta_rad() - -0.615).abs() < 1e-3,
            "{}",
            out.theta_rad()
        );
        assert_eq!(out.composed(), &[0.0, 0.0, 0.0, 2.0, 0.0, 1.8, 1.0, 0.2]);
        assert_eq!(
            out.speed_cap().unwrap(),
            &[0.0, 0.0, 3.0, 40.0, 20.0, 53.0, 3.0, 0.0]
        );
    }

    #[test]
    fn every_method_name_gives_the_papers_theta() {
        // (--method, θ of Section 5.5)
        let cases = [
            ("pf", -0.615),
            ("pmf-or", 0.000),
            ("pmf", 0.002),
            ("pmf-limit", 0.524),
        ];
        for (method, theta) in cases {
            let out = request(&with_paper(&["--method", method]))
                .unwrap()
                .compose();
            assert!((out.theta_rad() - theta).abs() < 1e-3, "{method}");
        }
    }

    #[test]
    fn the_json_has_the_documented_keys_in_grid_order() {
        let request = request(&with_paper(&["--json"])).unwrap();
        let json = parse(&render_json(&request, &request.compose()));
        for key in [
            "directions",
            "activation",
            "restraint",
            "composed",
            "speed_cap",
            "theta",
            "phi",
        ] {
            assert!(json.get(key).is_some(), "missing {key}");
        }
        assert_eq!(json["directions"].as_array().unwrap().len(), 8);
        assert_eq!(json["directions"][0], -std::f64::consts::PI);
        assert_eq!(json["composed"][3], 2.0);
        assert_eq!(json["speed_cap"][5], 53.0);
        assert!((json["theta"].as_f64().unwrap() - -0.615).abs() < 1e-3);
        let phi = json["phi"].as_f64().unwrap();
        assert!(phi > 20.0 && phi < 40.0, "{phi}");
        assert_eq!(json["method"], "pf");
        assert_eq!(json["admissible"], true);
        assert_eq!(json["decided_by"], serde_json::Value::Null);
        // The documented keys lead, in order.
        let text = render_json(&request, &request.compose());
        assert!(text.starts_with(r#"{"directions":[-3.14"#), "{text}");
        let positions: Vec<usize> = [
            "\"activation\"",
            "\"restraint\"",
            "\"composed\"",
            "\"speed_cap\"",
            "\"theta\"",
            "\"phi\"",
        ]
        .iter()
        .map(|key| text.find(key).unwrap())
        .collect();
        assert!(positions.is_sorted(), "{text}");
    }

    #[test]
    fn without_tf_the_speed_cap_and_phi_are_null() {
        let request = request(&["--pf=0,0,0,0,1,0,0,0"]).unwrap();
        let out = request.compose();
        let json = parse(&render_json(&request, &out));
        assert_eq!(json["speed_cap"], serde_json::Value::Null);
        assert_eq!(json["phi"], serde_json::Value::Null);
        // Wanted straight ahead with no speed allowed: the robot turns on the spot, a quarter
        // toward the side holding more F* (a tie: right).
        assert_eq!(json["theta"], std::f64::consts::FRAC_PI_2);
        assert_eq!(json["v_cm_s"], 0.0);
        assert!(render_table(&request, &out).contains("φ = none"));
    }

    #[test]
    fn sa_lets_the_claiming_module_decide() {
        let request = request(&with_paper(&["--method", "sa", "--claim", "2"])).unwrap();
        let out = request.compose();
        assert_eq!(out.decided_by(), Some(ModuleId::COMPASS));
        assert_eq!(parse(&render_json(&request, &out))["decided_by"], 2);
        assert!(render_table(&request, &out).contains("decided by module #2"));
    }

    #[test]
    fn bad_input_is_refused_with_a_message_naming_the_argument() {
        // (arguments, the error message)
        let cases: [(&[&str], &str); 14] = [
            (
                &["--pf=0,0,0,0,0,0,0,0", "--pf=0,0,1.5,0,0,0,0,0"],
                "--pf #2, value 3: 1.5 is outside [-1, 1]",
            ),
            (
                &["--pf=0,0,0,0,0,0,0,0", "--tf=1,2,3,-4,5,6,7,8"],
                "--tf #1, value 4 is -4: it must be at least 0 cm",
            ),
            (
                &["--pf=0,0,0,0", "--tf=1,1e300,1,1"],
                "--tf #1, value 2 is 1e300: it must be at most 1000 cm",
            ),
            (
                &["--pf=0,0,zero,0,0,0,0,0"],
                "--pf #1, value 3: \"zero\" is not a number",
            ),
            (
                &["--pf=0,0,0,0,0,0,0,0", "--tf=0,0,0,0,0,0,0,x"],
                "--tf #1, value 8: \"x\" is not a number",
            ),
            (
                &["--pf=0,0,0,0,0,0,0,0", "--pf=0,0,0,0,0,0,0"],
                "--pf #2 has 7 values but --pf #1 has 8: every list needs one value per direction",
            ),
            (
                &["--pf=0,0,0,0", "--tf=1,1,1,1,1,1"],
                "--tf #1 has 6 values but --pf #1 has 4: every list needs one value per direction",
            ),
            (
                &["--pf=0,0,0"],
                "--pf #1: 3 directions is not supported: the grid needs an even count from 4 to \
                 64 (so that straight ahead, 0 rad, is a grid direction)",
            ),
            (
                &["--pf=0,0,0,0", "--pf=0,0,0,0", "--tf=1,1,1,1"],
                "--tf given 1 times but --pf 2 times: give one --tf per module, or none",
            ),
            (
                &["--pf=0,0,0,0", "--claim", "2"],
                "--claim 2: modules are numbered 1 to 1, in --pf order",
            ),
            (
                &["--pf=0,0,0,0", "--lambda", "-1"],
                "--lambda is -1: it must be at least 0",
            ),
            // The bound of a scenario's composer.lambda, in the loader's words.
            (
                &["--pf=0,0,0,0", "--lambda", "1e308"],
                "--lambda is 1e308: it must be at most 100",
            ),
            (
                &["--pf=0,0,0,0", "--lambda", "inf"],
                "--lambda is inf: it must be a number from 0 to 100",
            ),
            (
                &["--pf=0,0,0,0", "--lambda", "NaN"],
                "--lambda is NaN: it must be a number from 0 to 100",
            ),
        ];
        for (argv, message) in cases {
            let error = request(argv).unwrap_err();
            assert_eq!(error.to_string(), message, "{argv:?}");
        }
    }

    #[test]
    fn nan_and_infinite_values_are_refused() {
        assert!(matches!(
            request(&["--pf=0,nan,0,0"]),
            Err(ComposeArgsError::PfOutOfRange { position: 2, .. })
        ));
        assert!(matches!(
            request(&["--pf=0,0,0,0", "--tf=0,inf,0,0"]),
            Err(ComposeArgsError::TfOutOfRange { position: 2, .. })
        ));
    }

    #[test]
    fn clap_refuses_a_missing_pf_and_an_unknown_method() {
        assert!(TestCli::try_parse_from(["compose"]).is_err());
        assert!(TestCli::try_parse_from(["compose", "--method", "fuzzy", "--pf=0,0,0,0"]).is_err());
        // Negative values may follow --pf without `=`.
        let parsed = TestCli::try_parse_from(["compose", "--pf", "-1,0,0,0"]).unwrap();
        assert_eq!(parsed.args.pf, ["-1,0,0,0"]);
    }

    #[test]
    fn the_help_explains_the_methods_and_units() {
        let help = TestCli::command().render_long_help().to_string();
        for needle in ["pmf-or", "pmf-limit", "algebraic sum", "cm", "radians", "λ"] {
            assert!(help.contains(needle), "help lacks {needle:?}");
        }
    }

    #[test]
    fn directions_print_as_multiples_of_pi() {
        let cases = [
            (0, 8, "-π"),
            (1, 8, "-3π/4"),
            (2, 8, "-π/2"),
            (4, 8, "0"),
            (5, 8, "π/4"),
            (7, 8, "3π/4"),
            (1, 6, "-2π/3"),
            (5, 64, "-27π/32"),
        ];
        for (index, count, want) in cases {
            assert_eq!(pi_fraction(index, count), want, "θ_{index} of {count}");
        }
    }

    #[test]
    fn the_table_shows_every_stage_per_direction() {
        let request = request(&with_paper(&[])).unwrap();
        let table = render_table(&request, &request.compose());
        assert!(table.contains("-3π/4"), "{table}");
        assert!(table.contains("θ = -0.615"), "{table}");
        // Header, rule, 8 directions.
        let rows = table.lines().filter(|l| l.contains(" | ")).count();
        assert_eq!(rows, 9, "{table}");
    }

    #[test]
    fn an_all_forbidden_scene_reports_stop_and_rotate() {
        let request = request(&["--pf=-1,-1,-1,-1,-1,-1,-1,-1", "--pf=0,0,0,0,1,0,0,0"]).unwrap();
        let out = request.compose();
        assert!(!out.admissible());
        assert_eq!(parse(&render_json(&request, &out))["admissible"], false);
        assert!(render_table(&request, &out).contains("no admissible direction"));
    }
}
