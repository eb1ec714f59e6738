//! The representation's training data: standardised rows grouped by robot, the stratified
//! batches drawn from them, and the per-robot held-out split.
use super::model::Standardizer;
use crate::Result;
use candle_core::{Device, Tensor};
use irgail_core::dataset::Transitions;
use rand::Rng;

/// s, a, s' and c of the same rows (vectors, row-major, or `[rows, dim]` tensors).
#[derive(Debug, Clone)]
pub struct Rows<T> {
    /// States.
    pub s: T,
    /// Actions.
    pub a: T,
    /// Next states.
    pub s_next: T,
    /// Configurations.
    pub c: T,
}

/// Standardised training data grouped by robot, as tensors-to-be.
pub struct ReprData {
    /// Standardised s, a, s', c, row-major.
    pub s: Vec<f32>,
    /// Actions.
    pub a: Vec<f32>,
    /// Next states.
    pub s_next: Vec<f32>,
    /// Configurations.
    pub c: Vec<f32>,
    /// Row indices of each robot.
    pub by_robot: Vec<Vec<usize>>,
    /// The dataset's robot id of each entry of `by_robot`.
    pub robot_ids: Vec<u32>,
    /// (obs, act, cfg) dimensions.
    pub dims: (usize, usize, usize),
}

impl ReprData {
    /// Standardises the rows `rows` of `t` with `norm`.
    pub fn new(
        t: &Transitions,
        rows: &[usize],
        norm: &(Standardizer, Standardizer, Standardizer),
    ) -> Self {
        let (od, ad, cd) = (t.obs_dim, t.act_dim, t.cfg_dim);
        let pick = |v: &[f32], w: usize| gather(v, w, rows);
        let robots = rows
            .iter()
            .map(|&i| t.robot[i] as usize)
            .max()
            .map_or(0, |m| m + 1);
        let mut by_robot = vec![Vec::new(); robots];
        for (k, &i) in rows.iter().enumerate() {
            by_robot[t.robot[i] as usize].push(k);
        }
        let robot_ids = (0..robots as u32)
            .filter(|&r| !by_robot[r as usize].is_empty())
            .collect();
        by_robot.retain(|r| !r.is_empty());
        Self {
            s: norm.0.apply(&pick(&t.s, od)),
            a: norm.1.apply(&pick(&t.a, ad)),
            s_next: norm.0.apply(&pick(&t.s_next, od)),
            c: norm.2.apply(&pick(&t.c, cd)),
            by_robot,
            robot_ids,
            dims: (od, ad, cd),
        }
    }

    /// s, a, s', c of the given rows, row-major.
    pub fn rows(&self, rows: &[usize]) -> Rows<Vec<f32>> {
        let (od, ad, cd) = self.dims;
        Rows {
            s: gather(&self.s, od, rows),
            a: gather(&self.a, ad, rows),
            s_next: gather(&self.s_next, od, rows),
            c: gather(&self.c, cd, rows),
        }
    }

    /// s, a, s', c of the given rows as `[rows, dim]` tensors.
    pub fn batch(&self, rows: &[usize], dev: &Device) -> Result<Rows<Tensor>> {
        let (od, ad, cd) = self.dims;
        let r = self.rows(rows);
        let n = rows.len();
        Ok(Rows {
            s: Tensor::from_vec(r.s, (n, od), dev)?,
            a: Tensor::from_vec(r.a, (n, ad), dev)?,
            s_next: Tensor::from_vec(r.s_next, (n, od), dev)?,
            c: Tensor::from_vec(r.c, (n, cd), dev)?,
        })
    }

    /// `per` rows from every robot, with replacement.
    pub fn stratified(&self, per: usize, rng: &mut impl Rng) -> Vec<usize> {
        self.stratified_among(per, None, rng)
    }

    /// `per` rows from every robot whose entry of `among` (indexed like `by_robot`) is true,
    /// or from every robot when `among` is `None`; with replacement, in robot order.
    pub fn stratified_among(
        &self,
        per: usize,
        among: Option<&[bool]>,
        rng: &mut impl Rng,
    ) -> Vec<usize> {
        self.by_robot
            .iter()
            .enumerate()
            .filter(|(k, _)| among.is_none_or(|m| m[*k]))
            .flat_map(|(_, rows)| {
                (0..per)
                    .map(|_| rows[rng.random_range(0..rows.len())])
                    .collect::<Vec<_>>()
            })
            .collect()
    }
}

/// Rows `rows` of a row-major matrix `v` of width `w`, in that order.
pub(crate) fn gather(v: &[f32], w: usize, rows: &[usize]) -> Vec<f32> {
    let mut out = Vec::with_capacity(rows.len() * w);
    for &i in rows {
        out.extend_from_slice(&v[i * w..(i + 1) * w]);
    }
    out
}

/// Splits each robot's rows: the last `fraction` of them (in file order) are held out.
pub fn split_holdout(t: &Transitions, fraction: f64) -> (Vec<usize>, Vec<usize>) {
    let robots = t.robot.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut by = vec![Vec::new(); robots];
    for (i, &r) in t.robot.iter().enumerate() {
        by[r as usize].push(i);
    }
    let (mut train, mut held) = (Vec::new(), Vec::new());
    for rows in by {
        let k = ((rows.len() as f64) * fraction).ceil() as usize;
        let cut = rows
            .len()
            .saturating_sub(k.min(rows.len().saturating_sub(1)));
        train.extend_from_slice(&rows[..cut]);
        held.extend_from_slice(&rows[cut..]);
    }
    (train, held)
}
