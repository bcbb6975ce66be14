//! What white height noise does to IRI: the noise floor of a scanned profile.
//!
//! The IRI filter is linear up to the final |·|: `y_i = Σ h_n s_{i−n}` with `h_n = C·STⁿ·PR`
//! (the golden car's response to a unit slope) and slopes `s_j = (e_{j+k} − e_j)/(k·dx)`. For
//! white height noise of σ per sample, `var y = σ²/(k·dx)² · Σ_n (h_n − h_{n−k})²`; with a
//! Gaussian output, its mean |y| is `√(2/π)·σ_y`. A Gaussian road and independent noise add in
//! variance, so the measured IRI is ≈ `√(IRI_true² + IRI_noise²)`.

use roadscan::iri::{base_samples, IriError, QuarterCar};

/// Length of the impulse response summed, m (the car's transient decays over ≈ 8.6 m).
const RESPONSE_LENGTH_M: f64 = 200.0;

/// Mean RS, m/km, that white height noise of `sigma_m` per sample at `dx_m` produces alone.
pub fn noise_iri_m_per_km(sigma_m: f64, dx_m: f64, pre_smoothed: bool) -> Result<f64, IriError> {
    let car = QuarterCar::GOLDEN.discretise(dx_m)?;
    let k = base_samples(dx_m, pre_smoothed);
    let n = (RESPONSE_LENGTH_M / dx_m).ceil() as usize + k;
    let mut h = Vec::with_capacity(n);
    let mut z = car.pr;
    for _ in 0..n {
        h.push(z[2] - z[0]);
        let mut next = [0.0; 4];
        for (r, row) in car.st.iter().enumerate() {
            next[r] = row.iter().zip(&z).map(|(a, b)| a * b).sum();
        }
        z = next;
    }
    let sum: f64 = (0..n)
        .map(|i| {
            let before = i
                .checked_sub(k)
                .and_then(|j| h.get(j))
                .copied()
                .unwrap_or(0.0);
            let d = h.get(i).copied().unwrap_or(0.0) - before;
            d * d
        })
        .sum();
    let sigma_y = sigma_m / (k as f64 * dx_m) * sum.sqrt();
    Ok((2.0 / std::f64::consts::PI).sqrt() * sigma_y * 1000.0)
}

/// IRI expected from a profile of true IRI `true_m_per_km` measured with white noise that
/// alone gives `noise_m_per_km`.
pub fn with_noise(true_m_per_km: f64, noise_m_per_km: f64) -> f64 {
    true_m_per_km.hypot(noise_m_per_km)
}

#[cfg(test)]
mod tests {
    use super::*;
    use roadscan::iri::{simulate, IriConfig};

    /// Deterministic Gaussian noise (xorshift + Box–Muller) for the check below.
    fn gaussian(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        let mut u = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            ((s >> 11) + 1) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| (-2.0 * u().ln()).sqrt() * (std::f64::consts::TAU * u()).cos())
            .collect()
    }

    #[test]
    fn the_formula_matches_a_simulation_of_pure_noise() {
        for dx in [0.05, 0.1] {
            let sigma_mm = 0.5;
            let e: Vec<f64> = gaussian((5000.0 / dx) as usize, 42)
                .iter()
                .map(|g| g * sigma_mm)
                .collect();
            let sim = simulate(&e, dx, &IriConfig::default())
                .unwrap()
                .iri_m_per_km();
            let floor = noise_iri_m_per_km(sigma_mm / 1000.0, dx, false).unwrap();
            assert!(
                (sim / floor - 1.0).abs() < 0.02,
                "dx {dx}: sim {sim} formula {floor}"
            );
        }
    }

    #[test]
    fn noise_adds_in_quadrature() {
        assert!((with_noise(3.0, 4.0) - 5.0).abs() < 1e-12);
    }
}
