//! Robot instances of one family stepped in parallel on Rust threads (the GIL released), for
//! the Gymnasium `VectorEnv` in `python/irgail/vector.py`, which does the next-step autoreset.
use crate::errors::value;
use crate::families;
use irgail_core::{Env, ThreadedVecEnv};
use irgail_robots::{ObsMode, RobotEnv, RobotState};
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyList;

/// What one vectorised step gives Python: observations, rewards, the two flags, the instability
/// flag, the reward terms' values and presence (`[num_envs, terms]`, columns as `term_names`).
type StepOut<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<bool>>,
);

/// A state as two arrays, `(qpos, qvel)`.
type StateOut<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// `num_envs` robots of one family, any mix of configurations, stepped on `threads` threads.
#[pyclass(module = "irgail._native", unsendable)]
pub struct NativeVecEnv {
    venv: ThreadedVecEnv<RobotEnv>,
    names: Vec<&'static str>,
}

#[pymethods]
impl NativeVecEnv {
    #[new]
    #[pyo3(signature = (family, configs, obs="angle", threads=2))]
    fn new(family: &str, configs: &Bound<'_, PyList>, obs: &str, threads: usize) -> PyResult<Self> {
        let f = families::family(family)?;
        let mode: ObsMode = obs.parse().map_err(value)?;
        if configs.is_empty() {
            return Err(value("a vector env needs at least one configuration"));
        }
        let envs = configs
            .iter()
            .map(|c| RobotEnv::new(&families::config(f, Some(&c))?, mode).map_err(value))
            .collect::<PyResult<Vec<_>>>()?;
        // The reward terms a finite step reports, in the family's order.
        let mut probe = RobotEnv::new(envs[0].config(), mode).map_err(value)?;
        probe.reset(Some(0));
        let zero = vec![0.0; probe.act_dim()];
        let names = probe
            .step(&zero)
            .map_err(value)?
            .info
            .terms
            .iter()
            .map(|t| t.name)
            .collect();
        Ok(Self {
            venv: ThreadedVecEnv::new(envs, threads.max(1)).map_err(value)?,
            names,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.venv.num_envs()
    }
    #[getter]
    fn obs_dim(&self) -> usize {
        self.venv.obs_dim()
    }
    #[getter]
    fn act_dim(&self) -> usize {
        self.venv.act_dim()
    }
    /// The reward terms' names: the columns of `step`'s terms.
    #[getter]
    fn term_names(&self) -> Vec<&'static str> {
        self.names.clone()
    }
    /// Threads stepping the envs (the caller's included).
    #[getter]
    fn threads(&self) -> usize {
        self.venv.pool().map_or(1, |p| p.threads())
    }

    /// Starts new episodes in envs `indices` from exactly these states (`[k, nq]`, `[k, nv]`);
    /// returns their observations `[k, obs]`.
    fn set_states<'py>(
        &mut self,
        py: Python<'py>,
        indices: Vec<usize>,
        qpos: PyReadonlyArray2<'py, f64>,
        qvel: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.venv.num_envs();
        if qpos.shape()[0] != indices.len() || qvel.shape()[0] != indices.len() {
            return Err(value(format!(
                "set_states got {} indices, {} qpos rows and {} qvel rows",
                indices.len(),
                qpos.shape()[0],
                qvel.shape()[0]
            )));
        }
        let (qp, qv) = (qpos.as_array(), qvel.as_array());
        let mut obs = Vec::with_capacity(indices.len() * self.venv.obs_dim());
        for (row, &i) in indices.iter().enumerate() {
            let env = self
                .venv
                .envs_mut()
                .get_mut(i)
                .ok_or_else(|| value(format!("env index {i} is out of range for {n} envs")))?;
            let state = RobotState {
                qpos: qp.row(row).to_vec(),
                qvel: qv.row(row).to_vec(),
            };
            obs.extend(env.set_state(&state).map_err(value)?);
        }
        PyArray1::from_vec(py, obs).reshape([indices.len(), self.venv.obs_dim()])
    }

    /// Steps every env whose `skip` entry is false with its row of `actions` (`[n, act]`), in
    /// parallel and without autoreset. Skipped envs' rows are zeros.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
        skip: PyReadonlyArray1<'py, bool>,
    ) -> PyResult<StepOut<'py>> {
        let (n, act, obs_dim) = (
            self.venv.num_envs(),
            self.venv.act_dim(),
            self.venv.obs_dim(),
        );
        if actions.shape() != [n, act] {
            return Err(value(format!(
                "actions must have shape ({n}, {act}), got {:?}",
                actions.shape()
            )));
        }
        let a: Vec<f64> = actions.as_array().iter().copied().collect();
        let skip: Vec<bool> = skip.as_array().to_vec();
        let venv = &mut self.venv;
        let steps = py
            .detach(|| venv.step_without_reset(&a, &skip))
            .map_err(value)?;
        let k = self.names.len();
        let mut obs = vec![0.0; n * obs_dim];
        let (mut rew, mut term, mut trunc, mut unst) =
            (vec![0.0; n], vec![false; n], vec![false; n], vec![false; n]);
        let (mut terms, mut present) = (vec![0.0; n * k], vec![false; n * k]);
        for (i, s) in steps.iter().enumerate() {
            let Some(s) = s else { continue };
            obs[i * obs_dim..(i + 1) * obs_dim].copy_from_slice(&s.obs);
            (rew[i], term[i], trunc[i], unst[i]) =
                (s.reward, s.terminated, s.truncated, s.info.unstable);
            for t in &s.info.terms {
                if let Some(j) = self.names.iter().position(|n| *n == t.name) {
                    terms[i * k + j] = t.value;
                    present[i * k + j] = true;
                }
            }
        }
        Ok((
            PyArray1::from_vec(py, obs).reshape([n, obs_dim])?,
            PyArray1::from_vec(py, rew),
            PyArray1::from_vec(py, term),
            PyArray1::from_vec(py, trunc),
            PyArray1::from_vec(py, unst),
            PyArray1::from_vec(py, terms).reshape([n, k])?,
            PyArray1::from_vec(py, present).reshape([n, k])?,
        ))
    }

    /// Env `i`'s current `(qpos, qvel)`.
    fn state<'py>(&self, py: Python<'py>, i: usize) -> PyResult<StateOut<'py>> {
        let env = self.venv.envs().get(i).ok_or_else(|| {
            value(format!(
                "env index {i} is out of range for {} envs",
                self.venv.num_envs()
            ))
        })?;
        let s = env.state();
        Ok((
            PyArray1::from_vec(py, s.qpos),
            PyArray1::from_vec(py, s.qvel),
        ))
    }
}
