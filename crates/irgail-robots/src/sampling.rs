//! Robot sampling for the paper's protocol: training robots (experts and random-rollout robots)
//! and interpolation targets are drawn from a ball B in the family's configuration space;
//! extrapolation targets from the space outside it.
//!
//! Coordinates are normalised to the unit cube of the configuration space (0 = a parameter's
//! lower bound, 1 = its upper bound), so one radius means the same for every family.
//!
//! **Choice (the paper gives no centre or radius):** B is centred at the cube's centre (0.5 in
//! every dimension) with radius 0.2; extrapolation targets are at least 0.35 from the centre
//! (a 0.15 gap between B's surface and the nearest extrapolation target), inside the cube.
//! Sampling is uniform in the region, by rejection, from a seeded generator.
use crate::{Family, RobotConfig, RobotError};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// A ball in normalised configuration coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ball {
    /// Centre, one coordinate per parameter, each in [0, 1].
    pub centre: Vec<f64>,
    /// Radius (normalised units).
    pub radius: f64,
    /// Extrapolation targets are at least this far from the centre.
    pub outside_min: f64,
}

impl Ball {
    /// The default ball of a family (see the module docs for the choice).
    pub fn default_for(family: Family) -> Self {
        Self {
            centre: vec![0.5; family.params().len()],
            radius: 0.2,
            outside_min: 0.35,
        }
    }

    /// Normalised distance of a configuration from the centre.
    pub fn distance(&self, config: &RobotConfig) -> f64 {
        config
            .normalised()
            .iter()
            .zip(&self.centre)
            .map(|(u, c)| (u - c).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// Whether `config` lies in the ball.
    pub fn contains(&self, config: &RobotConfig) -> bool {
        self.distance(config) <= self.radius
    }

    fn draw(
        &self,
        family: Family,
        n: usize,
        seed: u64,
        accept: impl Fn(f64) -> bool,
    ) -> Result<Vec<RobotConfig>, RobotError> {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let d = family.params().len();
        let mut out = Vec::with_capacity(n);
        let mut tries = 0usize;
        while out.len() < n {
            tries += 1;
            assert!(tries < 1_000_000, "the sampling region is empty");
            let u: Vec<f64> = (0..d).map(|_| rng.random_range(0.0..=1.0)).collect();
            let dist = u
                .iter()
                .zip(&self.centre)
                .map(|(a, c)| (a - c).powi(2))
                .sum::<f64>()
                .sqrt();
            if accept(dist) {
                out.push(RobotConfig::from_normalised(family, &u)?);
            }
        }
        Ok(out)
    }

    /// `n` robots drawn uniformly from the ball (training robots, interpolation targets).
    pub fn sample_inside(
        &self,
        family: Family,
        n: usize,
        seed: u64,
    ) -> Result<Vec<RobotConfig>, RobotError> {
        self.draw(family, n, seed, |d| d <= self.radius)
    }

    /// `n` robots drawn uniformly from the whole configuration space (the unit cube).
    pub fn sample_space(
        family: Family,
        n: usize,
        seed: u64,
    ) -> Result<Vec<RobotConfig>, RobotError> {
        let whole = Ball {
            centre: vec![0.5; family.params().len()],
            radius: f64::INFINITY,
            outside_min: 0.0,
        };
        whole.draw(family, n, seed, |_| true)
    }

    /// `n` extrapolation targets spread over directions: from 256 robots drawn as by
    /// [`Ball::sample_outside`], first the one whose factors are largest on average (the
    /// longest, heaviest, strongest robot; the authors' IDP target is longer and heavier than
    /// its experts), then each time the candidate farthest from those already chosen.
    pub fn sample_outside_spread(
        &self,
        family: Family,
        n: usize,
        seed: u64,
    ) -> Result<Vec<RobotConfig>, RobotError> {
        let pool = self.sample_outside(family, 256.max(n), seed)?;
        let u: Vec<Vec<f64>> = pool.iter().map(RobotConfig::normalised).collect();
        let dist = |a: &[f64], b: &[f64]| -> f64 {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let mut picked: Vec<usize> = Vec::with_capacity(n);
        if n > 0 {
            let first = (0..u.len())
                .max_by(|&a, &b| mean(&u[a]).total_cmp(&mean(&u[b])))
                .expect("a non-empty pool");
            picked.push(first);
        }
        while picked.len() < n {
            let next = (0..u.len())
                .filter(|i| !picked.contains(i))
                .max_by(|&a, &b| {
                    let d = |i: usize| {
                        picked
                            .iter()
                            .map(|&p| dist(&u[i], &u[p]))
                            .fold(f64::INFINITY, f64::min)
                    };
                    d(a).total_cmp(&d(b))
                })
                .expect("more candidates than targets");
            picked.push(next);
        }
        Ok(picked.into_iter().map(|i| pool[i].clone()).collect())
    }

    /// `n` robots drawn uniformly from the cube at least `outside_min` from the centre
    /// (extrapolation targets).
    pub fn sample_outside(
        &self,
        family: Family,
        n: usize,
        seed: u64,
    ) -> Result<Vec<RobotConfig>, RobotError> {
        self.draw(family, n, seed, |d| d >= self.outside_min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_fall_in_their_regions_reproducibly() {
        for family in Family::ALL {
            let ball = Ball::default_for(family);
            let inside = ball.sample_inside(family, 50, 1).unwrap();
            assert!(inside.iter().all(|c| ball.contains(c)), "{family}");
            let outside = ball.sample_outside(family, 50, 2).unwrap();
            assert!(
                outside
                    .iter()
                    .all(|c| ball.distance(c) >= 0.35 && !ball.contains(c)),
                "{family}"
            );
            assert_eq!(inside, ball.sample_inside(family, 50, 1).unwrap(), "seeded");
            assert_ne!(inside, ball.sample_inside(family, 50, 3).unwrap());
            // Inside samples spread over the ball, not only its centre.
            assert!(inside.iter().any(|c| ball.distance(c) > 0.1), "{family}");
            // The whole space: some robots in B, some beyond the extrapolation threshold.
            let space = Ball::sample_space(family, 200, 4).unwrap();
            assert!(space.iter().any(|c| ball.contains(c)), "{family}");
            assert!(space.iter().any(|c| ball.distance(c) > 0.35), "{family}");
        }
    }

    /// Spread extrapolation targets: outside B, the first larger than B's centre in every
    /// factor on average, the second on the other side of the centre from it.
    #[test]
    fn spread_targets_go_in_different_directions() {
        for family in Family::ALL {
            let ball = Ball::default_for(family);
            let t = ball.sample_outside_spread(family, 3, 7002).unwrap();
            assert_eq!(t.len(), 3);
            assert!(t.iter().all(|c| ball.distance(c) >= 0.35), "{family}");
            let centred =
                |c: &RobotConfig| -> Vec<f64> { c.normalised().iter().map(|u| u - 0.5).collect() };
            let (a, b) = (centred(&t[0]), centred(&t[1]));
            assert!(a.iter().sum::<f64>() > 0.0, "{family}: {a:?}");
            let dot: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert!(dot < 0.0, "{family}: {a:?} and {b:?} point the same way");
            assert_eq!(t, ball.sample_outside_spread(family, 3, 7002).unwrap());
        }
    }
}
