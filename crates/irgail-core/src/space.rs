//! Continuous box spaces (Gymnasium's `Box`).
use rand::Rng;
use serde::{Deserialize, Serialize};

/// A box `[low, high]` in R^n; bounds may be infinite (observation spaces).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoxSpace {
    /// Lower bound per dimension.
    pub low: Vec<f64>,
    /// Upper bound per dimension.
    pub high: Vec<f64>,
}

impl BoxSpace {
    /// A box with the given bounds (same length).
    pub fn new(low: Vec<f64>, high: Vec<f64>) -> Self {
        assert_eq!(low.len(), high.len(), "box bounds must have equal length");
        Self { low, high }
    }

    /// The unbounded box of dimension `n`.
    pub fn unbounded(n: usize) -> Self {
        Self::new(vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n])
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.low.len()
    }

    /// Whether `x` lies inside (inclusive).
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.dim()
            && x.iter()
                .zip(&self.low)
                .zip(&self.high)
                .all(|((v, l), h)| v >= l && v <= h)
    }

    /// Clips `x` into the box in place.
    pub fn clip(&self, x: &mut [f64]) {
        for ((v, l), h) in x.iter_mut().zip(&self.low).zip(&self.high) {
            *v = v.clamp(*l, *h);
        }
    }

    /// A uniform sample (bounded boxes only), like Gymnasium's `Box.sample`.
    pub fn sample(&self, rng: &mut impl Rng) -> Vec<f64> {
        self.low
            .iter()
            .zip(&self.high)
            .map(|(l, h)| rng.random_range(*l..=*h))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn clip_and_contains() {
        let b = BoxSpace::new(vec![-1.0, 0.0], vec![1.0, 2.0]);
        let mut x = [3.0, -1.0];
        assert!(!b.contains(&x));
        b.clip(&mut x);
        assert_eq!(x, [1.0, 0.0]);
        assert!(b.contains(&x));
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for _ in 0..100 {
            assert!(b.contains(&b.sample(&mut rng)));
        }
    }
}
