//! Statistics of an experiment after the paper's section 6: per-method summaries of the steps to
//! goal (Table 5's Ave., SD, min, max, plus counts the paper does not give), Welch's
//! unequal-variance t-test between two methods, and the quartiles a box plot draws.
//!
//! Pure: every function takes its data as arguments and returns plain values, never NaN.
//!
//! # Trials that do not reach the goal
//!
//! They are not dropped: dropping them would make a method that often fails look fast. Each
//! counts with the step limit as its steps (see [`counted_steps`], the one place the rule lives),
//! which is a right-censored value: the true cost of a failed trial is unknown and at least the
//! limit, so means and t-tests with censored trials under-state the failing method's cost. Reports
//! flag it ("reached 18/20, 2 censored at 6000").

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};
use statrs::statistics::{Accumulate, OnlineVariance};

/// The outcome of one trial of one method: what the experiment runner records and every
/// statistic here reads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// The method's short name: "pf", "pmf", "sa", "pf-mom", ...
    pub method: String,
    /// 0-based; trial i uses the same seed for every method, so methods meet the same noise.
    pub trial: u32,
    /// The seed of the trial's noise.
    pub seed: u64,
    /// Whether the robot reached the goal within the step limit.
    pub reached_goal: bool,
    /// Steps (50 ms ticks) to the goal, or the step limit when not reached.
    pub steps: u64,
    /// Ticks in contact with a wall.
    pub collisions: u64,
    /// Entries into corridors off the planned path.
    pub wrong_corridor_entries: u32,
    /// Distance driven, cm.
    pub path_length_cm: f64,
    /// The smallest distance from the robot's body to a wall over the trial, cm.
    pub min_clearance_cm: f64,
    /// The longest stretch of ticks without motion (under 1 cm and 1°) before the goal.
    pub longest_stall_ticks: u64,
}

/// The steps a trial counts for in every statistic and plot: its steps when it reached the goal,
/// otherwise `step_limit` (a censored value; see the module docs), whatever its `steps` field
/// says. This is the only place that rule is written.
pub fn counted_steps(trial: &TrialResult, step_limit: u64) -> u64 {
    if trial.reached_goal {
        trial.steps
    } else {
        step_limit
    }
}

/// The counted steps (see [`counted_steps`]) of `method`'s trials, in trial order: the sample a
/// t-test compares.
pub fn steps_sample(trials: &[TrialResult], method: &str, step_limit: u64) -> Vec<f64> {
    let mut own: Vec<&TrialResult> = trials.iter().filter(|t| t.method == method).collect();
    own.sort_by_key(|t| t.trial);
    own.iter()
        .map(|t| counted_steps(t, step_limit) as f64)
        .collect()
}

/// One method's row of Table 5, with what else the experiment measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// The method's short name.
    pub method: String,
    /// Trials run (n).
    pub trials: u32,
    /// Trials that reached the goal (k of n).
    pub reached: u32,
    /// The step limit unreached trials count with.
    pub step_limit: u64,
    /// Mean counted steps (Table 5 "Ave.").
    pub mean_steps: f64,
    /// Sample standard deviation (n - 1) of the counted steps (Table 5 "SD"); `None` for one
    /// trial.
    pub sd_steps: Option<f64>,
    /// Fewest counted steps (Table 5 "min").
    pub min_steps: u64,
    /// Most counted steps (Table 5 "max").
    pub max_steps: u64,
    /// Collision ticks summed over trials.
    pub collisions: u64,
    /// Wrong-corridor entries summed over trials.
    pub wrong_corridor_entries: u64,
    /// Mean distance driven over all trials, reached or not, cm.
    pub mean_path_length_cm: f64,
    /// The smallest clearance of any trial, cm.
    pub min_clearance_cm: f64,
    /// The mean over trials of each trial's longest stall, ticks.
    pub mean_longest_stall_ticks: f64,
    /// The longest stall of any trial, ticks: a deadlock shows here.
    pub max_longest_stall_ticks: u64,
}

impl Summary {
    /// Summarises `method`'s trials among `trials` (others are ignored); `None` when it has none.
    pub fn of(trials: &[TrialResult], method: &str, step_limit: u64) -> Option<Self> {
        let own: Vec<&TrialResult> = trials.iter().filter(|t| t.method == method).collect();
        if own.is_empty() {
            return None;
        }
        let steps: Vec<u64> = own.iter().map(|t| counted_steps(t, step_limit)).collect();
        let moments = steps
            .iter()
            .fold(OnlineVariance::default(), |acc, &s| acc.push(s as f64));
        let path = own.iter().fold(OnlineVariance::default(), |acc, t| {
            acc.push(t.path_length_cm)
        });
        let stall = own.iter().fold(OnlineVariance::default(), |acc, t| {
            acc.push(t.longest_stall_ticks as f64)
        });
        Some(Self {
            method: method.to_owned(),
            trials: own.len() as u32,
            reached: own.iter().filter(|t| t.reached_goal).count() as u32,
            step_limit,
            mean_steps: moments.mean()?,
            sd_steps: moments.std_dev(),
            min_steps: *steps.iter().min()?,
            max_steps: *steps.iter().max()?,
            collisions: own.iter().map(|t| t.collisions).sum(),
            wrong_corridor_entries: own
                .iter()
                .map(|t| u64::from(t.wrong_corridor_entries))
                .sum(),
            mean_path_length_cm: path.mean()?,
            min_clearance_cm: own
                .iter()
                .map(|t| t.min_clearance_cm)
                .fold(f64::INFINITY, f64::min),
            mean_longest_stall_ticks: stall.mean()?,
            max_longest_stall_ticks: own.iter().map(|t| t.longest_stall_ticks).max()?,
        })
    }

    /// Trials that did not reach the goal and count as the step limit.
    pub fn censored(&self) -> u32 {
        self.trials - self.reached
    }
}

/// The size, mean and sample standard deviation of a sample: all a Welch test needs, so the
/// paper's published tables can be tested too.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SampleMoments {
    /// Sample size.
    pub n: u32,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n - 1).
    pub sd: f64,
}

impl SampleMoments {
    /// The moments of `sample`; `None` with fewer than 2 values or a non-finite value.
    pub fn of(sample: &[f64]) -> Option<Self> {
        if sample.len() < 2 || sample.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let moments = sample
            .iter()
            .fold(OnlineVariance::default(), |acc, &x| acc.push(x));
        Some(Self {
            n: u32::try_from(sample.len()).ok()?,
            mean: moments.mean()?,
            sd: moments.std_dev()?,
        })
    }
}

/// The result of Welch's t-test of two samples a and b.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Welch {
    /// t = (mean a - mean b) / sqrt(sd_a²/n_a + sd_b²/n_b): negative when a's mean is smaller
    /// (for steps: a is faster).
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom (not an integer).
    pub df: f64,
    /// Two-sided p-value, in [0, 1].
    pub p: f64,
}

impl Welch {
    /// Whether the difference is significant at level `alpha` (two-sided p < alpha).
    pub fn is_significant(&self, alpha: f64) -> bool {
        self.p < alpha
    }
}

/// Welch's unequal-variance t-test of samples `a` and `b`.
///
/// `None` when it is undefined: fewer than 2 values in either sample, a non-finite value, or zero
/// variance in both (the standard error is 0, t is 0/0 or infinite). Zero variance in one sample
/// is fine: df is then the other's n - 1.
pub fn welch(a: &[f64], b: &[f64]) -> Option<Welch> {
    welch_from_moments(SampleMoments::of(a)?, SampleMoments::of(b)?)
}

/// Welch's t-test from the samples' moments, as for a published table (the paper's Table 5).
/// `None` under the same conditions as [`welch`], or for a negative or non-finite sd.
pub fn welch_from_moments(a: SampleMoments, b: SampleMoments) -> Option<Welch> {
    let valid =
        |m: &SampleMoments| m.n >= 2 && m.mean.is_finite() && m.sd.is_finite() && m.sd >= 0.0;
    if !valid(&a) || !valid(&b) {
        return None;
    }
    // Squared standard errors of the two means.
    let se2_a = a.sd * a.sd / f64::from(a.n);
    let se2_b = b.sd * b.sd / f64::from(b.n);
    let se2 = se2_a + se2_b;
    if se2 <= 0.0 {
        return None;
    }
    let t = (a.mean - b.mean) / se2.sqrt();
    let df = se2 * se2 / (se2_a * se2_a / f64::from(a.n - 1) + se2_b * se2_b / f64::from(b.n - 1));
    if !t.is_finite() || !df.is_finite() || df <= 0.0 {
        return None;
    }
    let distribution = StudentsT::new(0.0, 1.0, df).ok()?;
    // The survival function keeps precision in the far tail, where 1 - cdf would round to 0.
    let p = (2.0 * distribution.sf(t.abs())).clamp(0.0, 1.0);
    if p.is_nan() {
        return None;
    }
    Some(Welch { t, df, p })
}

/// What a box plot draws for one sample: Tukey's box and whiskers.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BoxStats {
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// The smallest value at or above q1 - 1.5 IQR.
    pub whisker_low: f64,
    /// The largest value at or below q3 + 1.5 IQR.
    pub whisker_high: f64,
}

impl BoxStats {
    /// The box of `sample`; `None` when it is empty or holds a non-finite value. Quartiles
    /// interpolate linearly between order statistics (numpy's and plotters' default).
    pub fn of(sample: &[f64]) -> Option<Self> {
        if sample.is_empty() || sample.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let mut sorted = sample.to_vec();
        sorted.sort_by(f64::total_cmp);
        let q1 = percentile_of_sorted(&sorted, 0.25);
        let median = percentile_of_sorted(&sorted, 0.5);
        let q3 = percentile_of_sorted(&sorted, 0.75);
        let reach = 1.5 * (q3 - q1);
        let whisker_low = sorted
            .iter()
            .copied()
            .find(|&x| x >= q1 - reach)
            .unwrap_or(q1);
        let whisker_high = sorted
            .iter()
            .rev()
            .copied()
            .find(|&x| x <= q3 + reach)
            .unwrap_or(q3);
        Some(Self {
            q1,
            median,
            q3,
            whisker_low,
            whisker_high,
        })
    }
}

/// The `fraction` quantile (0..=1) of a sorted, non-empty slice, interpolating linearly.
fn percentile_of_sorted(sorted: &[f64], fraction: f64) -> f64 {
    let rank = fraction * (sorted.len() - 1) as f64;
    let below = rank.floor() as usize;
    let above = (below + 1).min(sorted.len() - 1);
    let weight = rank - below as f64;
    sorted[below] + (sorted[above] - sorted[below]) * weight
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Wikipedia, "Welch's t-test", example 1: two samples of 15 with similar variances.
    const WIKIPEDIA_A: [f64; 15] = [
        27.5, 21.0, 19.0, 23.6, 17.0, 17.9, 16.9, 20.1, 21.9, 22.6, 23.1, 19.6, 19.0, 21.7, 21.4,
    ];
    const WIKIPEDIA_B: [f64; 15] = [
        27.1, 22.0, 20.8, 23.4, 23.4, 23.5, 25.8, 22.0, 24.8, 20.2, 21.9, 22.1, 22.9, 20.5, 24.4,
    ];

    fn trial(method: &str, index: u32, reached_goal: bool, steps: u64) -> TrialResult {
        TrialResult {
            method: method.to_owned(),
            trial: index,
            seed: 1000 + u64::from(index),
            reached_goal,
            steps,
            collisions: u64::from(index % 2),
            wrong_corridor_entries: index % 3,
            path_length_cm: 100.0 * f64::from(index + 1),
            min_clearance_cm: 10.0 - f64::from(index),
            longest_stall_ticks: 10 * u64::from(index * index),
        }
    }

    fn assert_close(actual: f64, expected: f64, tolerance: f64) {
        assert!(
            (actual - expected).abs() <= tolerance,
            "{actual} is not within {tolerance} of {expected}"
        );
    }

    #[test]
    fn sample_moments_give_the_mean_and_the_n_minus_1_standard_deviation() {
        // Mean 5; squared deviations sum to 32, so the sample variance is 32 / 7 and the sd
        // sqrt(32 / 7) = 2.138089935299395 (numpy.std(ddof=1) agrees).
        let moments = SampleMoments::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap();
        assert_eq!(moments.n, 8);
        assert_close(moments.mean, 5.0, 1e-12);
        assert_close(moments.sd, 2.138_089_935_299_395, 1e-12);
    }

    #[test]
    fn welch_matches_the_wikipedia_example_as_scipy_computes_it() {
        // scipy.stats.ttest_ind(a, b, equal_var=False) gives t = -2.455356398286006,
        // p = 0.021378001462866992, df = 24.988529290231416. By the formula: mean a = 20.82,
        // sd a = 2.80489, mean b = 22.98667, sd b = 1.87563 (both n = 15), so
        // t = (20.82 - 22.98667) / sqrt(2.80489²/15 + 1.87563²/15) and
        // df = (s²a/15 + s²b/15)² / ((s²a/15)²/14 + (s²b/15)²/14).
        let result = welch(&WIKIPEDIA_A, &WIKIPEDIA_B).unwrap();
        assert_close(result.t, -2.455_356_398_286_006, 1e-9);
        assert_close(result.df, 24.988_529_290_231_416, 1e-9);
        assert_close(result.p, 0.021_378_001_462_866_992, 1e-9);
        assert!(result.is_significant(0.05));
        assert!(!result.is_significant(0.01));
    }

    #[test]
    fn welch_matches_wikipedia_example_2_with_unequal_sizes_and_variances() {
        // scipy: t = -2.225512039969852, p = 0.035484530830010394, df = 24.524634944257343.
        let a = [19.8, 20.4, 19.6, 17.8, 18.5, 18.9, 18.3, 18.9, 19.5, 22.0];
        let b = [
            28.2, 26.6, 20.1, 23.3, 25.2, 22.1, 17.7, 27.6, 20.6, 13.7, 23.2, 17.5, 20.6, 18.0,
            23.9, 21.6, 24.3, 20.4, 23.9, 13.3,
        ];
        let result = welch(&a, &b).unwrap();
        assert_close(result.t, -2.225_512_039_969_852, 1e-9);
        assert_close(result.df, 24.524_634_944_257_343, 1e-9);
        assert_close(result.p, 0.035_484_530_830_010_394, 1e-9);
    }

    #[test]
    fn welch_from_the_papers_table_5_finds_pf_faster_than_pmf_and_sa_but_not_than_mom() {
        // scipy.stats.ttest_ind_from_stats(1534.1, 103.0, 20, m, s, 20, equal_var=False).
        let pf = SampleMoments {
            n: 20,
            mean: 1534.1,
            sd: 103.0,
        };
        let cases = [
            // (mean, sd, t, df, p)
            (
                1758.4,
                96.7,
                -7.100_112_002_260_02,
                37.849_622_626_422_67,
                1.840_786_122_048_977_4e-8,
            ),
            (
                1975.3,
                534.5,
                -3.624_809_818_202_779,
                20.409_172_489_013_205,
                0.001_645_327_563_761_624_9,
            ),
            (
                1542.3,
                61.3,
                -0.305_950_022_745_739,
                30.959_179_962_632_803,
                0.761_690_656_978_882_6,
            ),
        ];
        for (mean, sd, t, df, p) in cases {
            let other = SampleMoments { n: 20, mean, sd };
            let result = welch_from_moments(pf, other).unwrap();
            assert_close(result.t, t, 1e-9);
            assert_close(result.df, df, 1e-9);
            assert_close(result.p, p, 1e-9 * p.max(1e-6));
        }
    }

    #[test]
    fn welch_with_one_constant_sample_uses_the_other_samples_degrees_of_freedom() {
        // scipy: t = 3.872983346207417, p = 0.030466291662170977, df = 3.
        let result = welch(&[5.0, 5.0, 5.0], &[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_close(result.t, 3.872_983_346_207_417, 1e-12);
        assert_close(result.df, 3.0, 1e-12);
        assert_close(result.p, 0.030_466_291_662_170_977, 1e-9);
    }

    #[test]
    fn welch_is_undefined_for_degenerate_samples() {
        let cases: [(&[f64], &[f64]); 6] = [
            (&[], &[1.0, 2.0]),
            (&[1.0], &[1.0, 2.0]),
            (&[1.0, 2.0], &[3.0]),
            (&[4.0, 4.0], &[4.0, 4.0, 4.0]),
            (&[4.0, 4.0], &[5.0, 5.0]),
            (&[1.0, f64::NAN], &[1.0, 2.0]),
        ];
        for (a, b) in cases {
            assert_eq!(welch(a, b), None, "a = {a:?}, b = {b:?}");
        }
        let negative_sd = SampleMoments {
            n: 5,
            mean: 1.0,
            sd: -1.0,
        };
        assert_eq!(welch_from_moments(negative_sd, negative_sd), None);
    }

    #[test]
    fn welch_p_stays_a_tiny_number_not_nan_for_overwhelming_differences() {
        // t is about -1e15 with df about 4, where the two-sided tail is about 1e-60.
        let result = welch(&[0.0, 1e-9, 2e-9], &[1e6, 1e6 + 1e-9, 1e6 + 2e-9]).unwrap();
        assert!(result.t < -1e12);
        assert!((0.0..1e-50).contains(&result.p), "p = {}", result.p);
    }

    #[test]
    fn unreached_trials_count_as_the_step_limit_not_their_recorded_steps() {
        assert_eq!(counted_steps(&trial("pf", 0, true, 1500), 6000), 1500);
        assert_eq!(counted_steps(&trial("pf", 0, false, 6000), 6000), 6000);
        assert_eq!(counted_steps(&trial("pf", 0, false, 2500), 6000), 6000);
    }

    #[test]
    fn summary_counts_censored_trials_in_every_step_statistic() {
        let trials = [
            trial("pf", 0, true, 1000),
            trial("pf", 1, true, 2000),
            trial("pf", 2, false, 4321),
            trial("pmf", 0, true, 7),
        ];
        let summary = Summary::of(&trials, "pf", 3000).unwrap();
        assert_eq!(summary.trials, 3);
        assert_eq!(summary.reached, 2);
        assert_eq!(summary.censored(), 1);
        assert_close(summary.mean_steps, 2000.0, 1e-9);
        assert_close(summary.sd_steps.unwrap(), 1000.0, 1e-9);
        assert_eq!((summary.min_steps, summary.max_steps), (1000, 3000));
        assert_eq!(summary.collisions, 1);
        assert_eq!(summary.wrong_corridor_entries, 3);
        assert_close(summary.mean_path_length_cm, 200.0, 1e-9);
        assert_close(summary.min_clearance_cm, 8.0, 1e-12);
        // Stalls 0, 10 and 40 ticks: mean 50 / 3, longest 40.
        assert_close(summary.mean_longest_stall_ticks, 50.0 / 3.0, 1e-9);
        assert_eq!(summary.max_longest_stall_ticks, 40);
    }

    #[test]
    fn summary_of_one_trial_has_no_standard_deviation_and_of_none_is_absent() {
        let trials = [trial("sa", 0, true, 1234)];
        let summary = Summary::of(&trials, "sa", 6000).unwrap();
        assert_eq!(summary.sd_steps, None);
        assert_eq!(summary.mean_steps, 1234.0);
        assert_eq!(Summary::of(&trials, "pf", 6000), None);
    }

    #[test]
    fn steps_sample_is_in_trial_order_with_censoring_applied() {
        let trials = [
            trial("pf", 2, true, 30),
            trial("pmf", 0, true, 99),
            trial("pf", 0, true, 10),
            trial("pf", 1, false, 20),
        ];
        assert_eq!(steps_sample(&trials, "pf", 500), vec![10.0, 500.0, 30.0]);
    }

    #[test]
    fn box_stats_interpolate_quartiles_and_stop_whiskers_at_data_within_the_fences() {
        // Quartiles of 1..=8 and 100: q1 = 3, median = 5, q3 = 7; fences at -3 and 13, so the
        // high whisker stops at 8 and 100 is an outlier.
        let sample = [100.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        let stats = BoxStats::of(&sample).unwrap();
        assert_eq!(
            stats,
            BoxStats {
                q1: 3.0,
                median: 5.0,
                q3: 7.0,
                whisker_low: 1.0,
                whisker_high: 8.0,
            }
        );
        assert_eq!(BoxStats::of(&[]), None);
        assert_eq!(BoxStats::of(&[2.0]).unwrap().median, 2.0);
    }

    fn sample() -> impl Strategy<Value = Vec<f64>> {
        prop::collection::vec(-1e6..1e6_f64, 0..30)
    }

    proptest! {
        #[test]
        fn welch_p_lies_in_the_unit_interval_and_nothing_is_nan(a in sample(), b in sample()) {
            if let Some(result) = welch(&a, &b) {
                prop_assert!((0.0..=1.0).contains(&result.p));
                prop_assert!(result.t.is_finite());
                prop_assert!(result.df.is_finite() && result.df > 0.0);
            }
        }

        #[test]
        fn swapping_the_samples_negates_t_and_keeps_df_and_p(a in sample(), b in sample()) {
            let forward = welch(&a, &b);
            let backward = welch(&b, &a);
            prop_assert_eq!(forward.is_some(), backward.is_some());
            if let (Some(forward), Some(backward)) = (forward, backward) {
                prop_assert_eq!(forward.t, -backward.t);
                prop_assert_eq!(forward.df, backward.df);
                prop_assert_eq!(forward.p, backward.p);
            }
        }

        #[test]
        fn welch_degrees_of_freedom_lie_between_the_smaller_n_minus_1_and_the_pooled_n_minus_2(
            a in prop::collection::vec(-1e3..1e3_f64, 2..30),
            b in prop::collection::vec(-1e3..1e3_f64, 2..30),
        ) {
            if let Some(result) = welch(&a, &b) {
                let smaller = (a.len().min(b.len()) - 1) as f64;
                let pooled = (a.len() + b.len() - 2) as f64;
                prop_assert!(result.df >= smaller - 1e-9 && result.df <= pooled + 1e-9);
            }
        }
    }
}
