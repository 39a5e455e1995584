//! Seeded noise: one ChaCha8 stream per noise source, all derived from the run's seed.
//!
//! Separate streams keep the sources independent: turning PSD noise on or off does not change the
//! wheel slip a seed produces, and a run's noise never depends on how often another source was
//! sampled. ChaCha8 is portable, so a seed gives the same numbers on every platform.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// A noise source, naming its stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub(crate) enum Source {
    /// The start pose (drawn once).
    Start = 1,
    /// PSD ranges.
    Psd = 2,
    /// The compass.
    Compass = 3,
    /// Wheel slip.
    Slip = 4,
}

/// A Gaussian stream for one source.
#[derive(Clone, Debug)]
pub(crate) struct Gaussian {
    rng: ChaCha8Rng,
}

impl Gaussian {
    /// The stream of `source` for `seed`.
    pub(crate) fn new(seed: u64, source: Source) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(source as u64);
        Self { rng }
    }

    /// A draw from N(0, sd²). Always consumes one standard normal draw, even when `sd` is 0, so
    /// that the stream's position depends only on how many draws were made.
    pub(crate) fn sample(&mut self, sd: f64) -> f64 {
        let z: f64 = StandardNormal.sample(&mut self.rng);
        sd * z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_of_one_seed_differ_by_source_and_repeat_by_seed() {
        let draws = |seed, source| {
            let mut g = Gaussian::new(seed, source);
            [g.sample(1.0), g.sample(1.0), g.sample(1.0)]
        };
        assert_eq!(draws(7, Source::Psd), draws(7, Source::Psd));
        assert_ne!(draws(7, Source::Psd), draws(7, Source::Slip));
        assert_ne!(draws(7, Source::Psd), draws(8, Source::Psd));
        assert_eq!(Gaussian::new(7, Source::Compass).sample(0.0), 0.0);
    }
}
