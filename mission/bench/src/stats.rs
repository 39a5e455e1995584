//! Latency statistics of a benchmark cell: percentiles (p50, p99, p99.9), maximum and sample
//! count from raw nanosecond samples, and the log-spaced histogram the report plots.
//!
//! Pure: samples in, figures out. Percentiles are nearest-rank (the smallest sample with at least
//! the fraction q of all samples at or below it), so every figure printed is a sample that was
//! actually measured, never an interpolation between two.

use serde::Serialize;

/// Percentiles, maximum and count of one set of latency samples, in µs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LatencyStats {
    /// Number of samples.
    pub samples: u64,
    /// Median, in µs.
    pub p50_us: f64,
    /// 99th percentile, in µs.
    pub p99_us: f64,
    /// 99.9th percentile, in µs.
    pub p999_us: f64,
    /// Largest sample, in µs.
    pub max_us: f64,
}

impl LatencyStats {
    /// The statistics of `samples_ns` (ns, in any order); `None` when there is no sample.
    pub fn from_ns(samples_ns: &[u64]) -> Option<Self> {
        let mut sorted = samples_ns.to_vec();
        sorted.sort_unstable();
        Self::from_sorted_ns(&sorted)
    }

    /// Like [`LatencyStats::from_ns`] for samples already sorted ascending.
    pub fn from_sorted_ns(sorted_ns: &[u64]) -> Option<Self> {
        let max = *sorted_ns.last()?;
        let us = |q: f64| ns_to_us(percentile_of_sorted(sorted_ns, q));
        Some(Self {
            samples: sorted_ns.len() as u64,
            p50_us: us(0.50),
            p99_us: us(0.99),
            p999_us: us(0.999),
            max_us: ns_to_us(max),
        })
    }
}

/// ns to µs.
pub fn ns_to_us(ns: u64) -> f64 {
    ns as f64 / 1_000.0
}

/// The nearest-rank `q`-quantile (`q` in [0, 1], clamped) of `sorted` (ascending, not empty):
/// the sample of rank ⌈q·n⌉ (rank 1 for q = 0).
pub fn percentile_of_sorted(sorted: &[u64], q: f64) -> u64 {
    debug_assert!(!sorted.is_empty());
    let n = sorted.len();
    let rank = (q.clamp(0.0, 1.0) * n as f64).ceil() as usize;
    sorted[rank.clamp(1, n) - 1]
}

/// One bar of a histogram: samples in `[low_us, high_us)` (the last bar includes its upper
/// bound).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HistogramBin {
    /// Lower edge, in µs.
    pub low_us: f64,
    /// Upper edge, in µs.
    pub high_us: f64,
    /// Samples in the bin.
    pub count: u64,
}

/// A histogram of `samples_ns` over `bins` bins spaced evenly in log(µs) from the smallest to the
/// largest sample (latencies span decades: a 4 µs median beside a 40 ms stall). Empty for no
/// samples or `bins` = 0; one bin when every sample is equal.
pub fn log_histogram(samples_ns: &[u64], bins: usize) -> Vec<HistogramBin> {
    let (Some(&min), Some(&max)) = (samples_ns.iter().min(), samples_ns.iter().max()) else {
        return Vec::new();
    };
    if bins == 0 {
        return Vec::new();
    }
    // Samples of 0 ns (a clock read twice within its resolution) sit in the first bin.
    let low = ns_to_us(min.max(1));
    let high = ns_to_us(max.max(1));
    if high <= low {
        return vec![HistogramBin {
            low_us: low,
            high_us: high,
            count: samples_ns.len() as u64,
        }];
    }
    let (log_low, log_high) = (low.ln(), high.ln());
    let width = (log_high - log_low) / bins as f64;
    let edge = |i: usize| (log_low + width * i as f64).exp();
    let mut histogram: Vec<HistogramBin> = (0..bins)
        .map(|i| HistogramBin {
            low_us: edge(i),
            high_us: if i + 1 == bins { high } else { edge(i + 1) },
            count: 0,
        })
        .collect();
    for &sample in samples_ns {
        let value = ns_to_us(sample.max(1)).ln();
        let index = (((value - log_low) / width).floor().max(0.0) as usize).min(bins - 1);
        histogram[index].count += 1;
    }
    histogram
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn latency_stats_pick_nearest_rank_samples() {
        // (samples in ns, expected p50, p99, p99.9, max in µs)
        let hundred: Vec<u64> = (1..=100).map(|i| i * 1_000).collect();
        let thousand: Vec<u64> = (1..=1000).map(|i| i * 1_000).collect();
        let cases: &[(&[u64], [f64; 4])] = &[
            (&[5_000], [5.0, 5.0, 5.0, 5.0]),
            (&[3_000, 1_000, 2_000], [2.0, 3.0, 3.0, 3.0]),
            (&hundred, [50.0, 99.0, 100.0, 100.0]),
            (&thousand, [500.0, 990.0, 999.0, 1000.0]),
        ];
        for (samples, [p50, p99, p999, max]) in cases {
            let stats = LatencyStats::from_ns(samples).unwrap();
            assert_eq!(stats.samples, samples.len() as u64);
            assert_eq!(
                (stats.p50_us, stats.p99_us, stats.p999_us, stats.max_us),
                (*p50, *p99, *p999, *max),
                "samples {samples:?}"
            );
        }
    }

    #[test]
    fn no_samples_give_no_statistics() {
        assert_eq!(LatencyStats::from_ns(&[]), None);
    }

    #[test]
    fn one_slow_sample_in_a_thousand_shows_in_the_max_but_not_the_p99() {
        let mut samples = vec![4_000; 999];
        samples.push(40_000_000);
        let stats = LatencyStats::from_ns(&samples).unwrap();
        assert_eq!(stats.p99_us, 4.0);
        assert_eq!(stats.p999_us, 4.0);
        assert_eq!(stats.max_us, 40_000.0);
    }

    #[test]
    fn histogram_counts_every_sample_once_in_log_spaced_bins() {
        let samples = [1_000, 10_000, 100_000, 1_000_000, 1_000_000];
        let histogram = log_histogram(&samples, 3);
        assert_eq!(histogram.len(), 3);
        let counts: Vec<u64> = histogram.iter().map(|b| b.count).collect();
        assert_eq!(counts, vec![1, 1, 3]);
        assert_eq!(histogram[0].low_us, 1.0);
        assert_eq!(histogram[2].high_us, 1_000.0);
        // Log spacing: each bin spans the same ratio (3 decades over 3 bins).
        let ratio = histogram[0].high_us / histogram[0].low_us;
        assert!((histogram[1].high_us / histogram[1].low_us - ratio).abs() < 1e-9);
    }

    #[test]
    fn histogram_of_equal_samples_is_one_bin_and_of_nothing_is_empty() {
        assert_eq!(log_histogram(&[7_000; 4], 10).len(), 1);
        assert_eq!(log_histogram(&[7_000; 4], 10)[0].count, 4);
        assert!(log_histogram(&[], 10).is_empty());
        assert!(log_histogram(&[1, 2], 0).is_empty());
    }

    proptest! {
        #[test]
        fn percentiles_are_ordered_measured_samples(
            samples in proptest::collection::vec(0u64..1 << 40, 1..500)
        ) {
            let stats = LatencyStats::from_ns(&samples).unwrap();
            prop_assert!(stats.p50_us <= stats.p99_us);
            prop_assert!(stats.p99_us <= stats.p999_us);
            prop_assert!(stats.p999_us <= stats.max_us);
            prop_assert_eq!(stats.max_us, ns_to_us(*samples.iter().max().unwrap()));
            prop_assert_eq!(stats.samples, samples.len() as u64);
            for figure in [stats.p50_us, stats.p99_us, stats.p999_us] {
                prop_assert!(samples.iter().any(|s| ns_to_us(*s) == figure));
            }
        }

        #[test]
        fn the_median_has_half_the_samples_at_or_below_it(
            samples in proptest::collection::vec(0u64..1 << 30, 1..500)
        ) {
            let stats = LatencyStats::from_ns(&samples).unwrap();
            let at_or_below = samples.iter().filter(|s| ns_to_us(**s) <= stats.p50_us).count();
            let below = samples.iter().filter(|s| ns_to_us(**s) < stats.p50_us).count();
            prop_assert!(2 * at_or_below >= samples.len());
            prop_assert!(2 * below < samples.len());
        }

        #[test]
        fn histogram_bins_hold_every_sample(
            samples in proptest::collection::vec(0u64..1 << 36, 1..300),
            bins in 1usize..40,
        ) {
            let histogram = log_histogram(&samples, bins);
            prop_assert_eq!(histogram.iter().map(|b| b.count).sum::<u64>(), samples.len() as u64);
        }
    }
}
