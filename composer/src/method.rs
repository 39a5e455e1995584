//! The choices a composer makes: how module activations combine (PF, the three PMF variants, SA),
//! how a direction is read off the composed function (BADD, MOM), and how the chosen directions
//! are averaged (the paper's linear mean, or a circular one that respects the wrap at ±π).
//!
//! Every choice parses from the short name used on command lines and in scenario files.

use std::fmt;
use std::str::FromStr;

/// How the modules' activations are combined, and whether they are combined at all.
///
/// Restraint is the same product (Eq. 8) for every method except [`Method::Subsumption`], where
/// only the deciding module's own restraint applies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Method {
    /// The paper's potential function: F = Σ_j δ+(f_j) (Eq. 7), in [0, m] for m modules.
    #[default]
    Pf,
    /// PMF with the fuzzy algebraic sum a + b - ab: the paper's PMF baseline in Table 5.
    PmfAlgebraic,
    /// PMF with the fuzzy logical OR, max(a, b) (Table 4, "∨").
    PmfOr,
    /// PMF with the limiting sum min(1, a + b) (Table 4, "⊕").
    PmfLimit,
    /// Subsumption (SA, Fig. 4 and Fig. 10): modules are layers in ascending [`frames::ModuleId`]
    /// order, the lowest id the highest layer (Avoid > Compass > MapNavi). The highest layer whose
    /// frame claims control decides alone, from its own PF and its own TF. When no layer claims,
    /// the lowest layer present (the highest id) decides: in a subsumption stack the bottom
    /// behaviour is the one that runs by default until a layer above suppresses it.
    Subsumption,
}

impl Method {
    /// Every method, in the order of the paper's discussion.
    pub const ALL: [Self; 5] = [
        Self::Pf,
        Self::PmfAlgebraic,
        Self::PmfOr,
        Self::PmfLimit,
        Self::Subsumption,
    ];

    /// The short name: `pf`, `pmf`, `pmf-or`, `pmf-limit` or `sa`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Pf => "pf",
            Self::PmfAlgebraic => "pmf",
            Self::PmfOr => "pmf-or",
            Self::PmfLimit => "pmf-limit",
            Self::Subsumption => "sa",
        }
    }

    /// Whether activations are fuzzy membership grades, limited to [0, 1] before combining.
    pub const fn is_fuzzy(self) -> bool {
        matches!(self, Self::PmfAlgebraic | Self::PmfOr | Self::PmfLimit)
    }

    /// Adds one module's activation `a` ≥ 0 to the activation `accumulated` so far (which starts
    /// at 0). Fuzzy methods first limit `a` to [0, 1]; SA adds like PF (it has one module).
    pub(crate) fn combine(self, accumulated: f64, a: f64) -> f64 {
        match self {
            Self::Pf | Self::Subsumption => accumulated + a,
            Self::PmfAlgebraic => {
                let a = a.min(1.0);
                accumulated + a - accumulated * a
            }
            Self::PmfOr => accumulated.max(a.min(1.0)),
            Self::PmfLimit => (accumulated + a).min(1.0),
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = ParseNameError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == text)
            .ok_or_else(|| ParseNameError {
                what: "composition method",
                given: text.to_owned(),
                expected: "pf, pmf, pmf-or, pmf-limit, sa",
            })
    }
}

/// How the chosen direction θ is read off the composed function F*.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Defuzz {
    /// Basic defuzzification distribution (Eq. 10): θ = Σ F*(θ_i)^λ θ_i / Σ F*(θ_i)^λ. The larger
    /// λ, the more the maximum dominates; the paper uses λ = 20. λ below 0 or NaN is read as 0
    /// (the plain mean of the admissible directions).
    Badd {
        /// The exponent λ, dimensionless.
        lambda: f64,
    },
    /// Mean of maxima: the mean of the θ_i where F* is maximal.
    Mom,
}

impl Defuzz {
    /// The paper's λ for BADD.
    pub const PAPER_LAMBDA: f64 = 20.0;

    /// BADD with the paper's λ = 20.
    pub const fn paper() -> Self {
        Self::Badd {
            lambda: Self::PAPER_LAMBDA,
        }
    }

    /// The short name: `badd` or `mom`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Badd { .. } => "badd",
            Self::Mom => "mom",
        }
    }
}

impl Default for Defuzz {
    fn default() -> Self {
        Self::paper()
    }
}

impl fmt::Display for Defuzz {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Badd { lambda } => write!(f, "badd(λ={lambda})"),
            Self::Mom => f.write_str("mom"),
        }
    }
}

impl FromStr for Defuzz {
    type Err = ParseNameError;

    /// `badd` (with the paper's λ = 20) or `mom`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        match text {
            "badd" => Ok(Self::paper()),
            "mom" => Ok(Self::Mom),
            _ => Err(ParseNameError {
                what: "defuzzifier",
                given: text.to_owned(),
                expected: "badd, mom",
            }),
        }
    }
}

/// How the weighted directions are averaged into θ. In a scenario's `[composer]` section:
/// `mean = "linear"` or `"circular"`.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Deserialize, serde::Serialize,
)]
#[serde(rename_all = "lowercase")]
pub enum AngleMean {
    /// The paper's arithmetic mean of the angles θ_i ∈ [-π, π). Directions just either side of
    /// straight behind (-π and 3π/4) average to the front-ish -π/8: harmless when the candidates
    /// cluster, which they do at λ = 20.
    #[default]
    Linear,
    /// The direction of the weighted sum of unit vectors, which respects the wrap at ±π. When the
    /// vectors cancel (a resultant below 1e-9 of the total weight), the linear mean is used.
    Circular,
}

impl AngleMean {
    /// The short name: `linear` or `circular`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Linear => "linear",
            Self::Circular => "circular",
        }
    }
}

impl fmt::Display for AngleMean {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for AngleMean {
    type Err = ParseNameError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        match text {
            "linear" => Ok(Self::Linear),
            "circular" => Ok(Self::Circular),
            _ => Err(ParseNameError {
                what: "angle mean",
                given: text.to_owned(),
                expected: "linear, circular",
            }),
        }
    }
}

/// A name that is not one of a choice's short names.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} {given:?} (expected one of: {expected})")]
pub struct ParseNameError {
    /// What was being parsed, e.g. "composition method".
    pub what: &'static str,
    /// The text given.
    pub given: String,
    /// The accepted names, comma-separated.
    pub expected: &'static str,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_parses_from_its_own_name() {
        for method in Method::ALL {
            assert_eq!(method.name().parse::<Method>(), Ok(method));
        }
    }

    #[test]
    fn an_unknown_method_name_lists_the_accepted_ones() {
        let error = "fuzzy".parse::<Method>().unwrap_err();
        assert_eq!(
            error.to_string(),
            "unknown composition method \"fuzzy\" (expected one of: pf, pmf, pmf-or, pmf-limit, sa)"
        );
    }

    #[test]
    fn defuzzifiers_and_means_parse_from_their_names() {
        assert_eq!("badd".parse::<Defuzz>(), Ok(Defuzz::Badd { lambda: 20.0 }));
        assert_eq!("mom".parse::<Defuzz>(), Ok(Defuzz::Mom));
        assert!("centroid".parse::<Defuzz>().is_err());
        assert_eq!("linear".parse::<AngleMean>(), Ok(AngleMean::Linear));
        assert_eq!("circular".parse::<AngleMean>(), Ok(AngleMean::Circular));
        assert!("polar".parse::<AngleMean>().is_err());
    }

    #[test]
    fn fuzzy_combinations_match_their_definitions() {
        // (method, a, b, a combined with b)
        let cases = [
            (Method::Pf, 0.8, 0.7, 1.5),
            (Method::PmfAlgebraic, 0.8, 0.5, 0.9),
            (Method::PmfOr, 0.3, 0.7, 0.7),
            (Method::PmfLimit, 0.8, 0.7, 1.0),
            (Method::PmfLimit, 0.2, 0.3, 0.5),
            // A gained activation above 1 is limited to a full grade first.
            (Method::PmfAlgebraic, 2.0, 0.5, 1.0),
            (Method::PmfOr, 2.0, 0.5, 1.0),
        ];
        for (method, a, b, want) in cases {
            let got = method.combine(method.combine(0.0, a), b);
            assert!((got - want).abs() < 1e-12, "{method}: {a} with {b} = {got}");
        }
    }
}
