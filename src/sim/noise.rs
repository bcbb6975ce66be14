//! Deterministic range noise for the emulator: a seeded generator, Gaussian samples.
//!
//! The same seed gives the same noise on every run, so emulator scans stay reproducible.
//! The generator is SplitMix64 (Steele, Lea, Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014), Gaussian deviates by the Box–Muller transform.

/// Seeded Gaussian noise with a fixed standard deviation.
#[derive(Debug, Clone)]
pub struct Noise {
    state: u64,
    sigma_m: f64,
}

/// SplitMix64 increment (the golden-ratio constant of the paper above).
const SPLITMIX_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

impl Noise {
    /// Noise of standard deviation `sigma_m` (metres); 0 turns it off.
    pub fn new(seed: u64, sigma_m: f64) -> Self {
        Self {
            state: seed,
            sigma_m,
        }
    }

    /// No noise at all.
    pub fn off() -> Self {
        Self::new(0, 0.0)
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(SPLITMIX_GAMMA);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1]: 53 random bits, never 0 (Box–Muller takes its logarithm).
    fn next_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }

    /// One Gaussian deviate, metres (0 when the noise is off, without consuming randomness).
    pub fn sample_m(&mut self) -> f64 {
        if self.sigma_m == 0.0 {
            return 0.0;
        }
        let (u1, u2) = (self.next_unit(), self.next_unit());
        self.sigma_m * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_noise_and_off_is_zero() {
        let (mut a, mut b) = (Noise::new(7, 0.01), Noise::new(7, 0.01));
        for _ in 0..100 {
            assert_eq!(a.sample_m(), b.sample_m());
        }
        assert_eq!(Noise::off().sample_m(), 0.0);
    }

    #[test]
    fn sample_statistics_match_sigma() {
        let sigma_m = 0.012;
        let mut noise = Noise::new(42, sigma_m);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| noise.sample_m()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        // Standard error of the mean is σ/√n ≈ 8.5e-5 m; of σ itself ≈ σ/√(2n) ≈ 0.5 %.
        assert!(
            mean.abs() < 4.0 * sigma_m / (n as f64).sqrt(),
            "mean {mean}"
        );
        assert!(
            (var.sqrt() / sigma_m - 1.0).abs() < 0.03,
            "sigma {}",
            var.sqrt()
        );
    }
}

/// A seeded SplitMix64 stream for everything random in the emulator except range noise.
///
/// [`Rng::fork`] derives an independent stream per purpose (per sensor, per wheel path), so
/// adding a consumer never shifts another's numbers.
#[derive(Debug, Clone)]
pub struct Rng {
    state: u64,
}

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// An independent stream named by `stream` (a purpose constant).
    pub fn fork(seed: u64, stream: u64) -> Self {
        let mut r = Self::new(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        r.next_u64();
        Self::new(r.next_u64())
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(SPLITMIX_GAMMA);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    pub fn unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.unit() - f64::EPSILON).max(0.0)
    }

    /// Standard normal deviate (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.unit(), self.unit());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}
