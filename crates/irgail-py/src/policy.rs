//! A trained policy (`irgail train-expert` or `irgail imitate` run directory) for Python.
use crate::errors::{chain, not_found, value};
use crate::families;
use irgail::expert::{self, Expert};
use irgail_core::BoxSpace;
use irgail_robots::RobotEnv;
use numpy::{PyArray1, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::SeedableRng;
use rand_pcg::Pcg64;
use std::path::PathBuf;

/// A policy with its frozen observation normalisation and the action space of its robot.
#[pyclass(module = "irgail._native", unsendable)]
pub struct NativePolicy {
    expert: Expert,
    space: BoxSpace,
    rng: Pcg64,
    dir: PathBuf,
}

#[pymethods]
impl NativePolicy {
    #[new]
    #[pyo3(signature = (path, seed=0))]
    fn new(path: PathBuf, seed: u64) -> PyResult<Self> {
        if !path.exists() {
            return Err(not_found("policy directory", &path));
        }
        let expert = expert::load_dir(&path).map_err(chain)?;
        let env = RobotEnv::new(&expert.run.robot, expert.run.obs).map_err(value)?;
        let space = irgail_core::Env::action_space(&env).clone();
        expert::check_fits(
            &expert,
            expert.run.robot.family(),
            irgail_core::Env::obs_dim(&env),
            space.dim(),
        )
        .map_err(chain)?;
        Ok(Self {
            expert,
            space,
            rng: Pcg64::seed_from_u64(seed),
            dir: path,
        })
    }

    /// The family the policy was trained on.
    #[getter]
    fn family(&self) -> &'static str {
        self.expert.run.robot.family().name()
    }
    /// The robot it was trained on, `{name: factor}`.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        families::config_dict(py, &self.expert.run.robot)
    }
    #[getter]
    fn obs_mode(&self) -> String {
        self.expert.run.obs.to_string()
    }
    #[getter]
    fn obs_dim(&self) -> usize {
        self.expert.policy.obs_dim()
    }
    #[getter]
    fn act_dim(&self) -> usize {
        self.expert.policy.act_dim()
    }
    /// The run's provenance (robot, observation mode, preset, seed, steps, code version) as JSON.
    #[getter]
    fn run_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.expert.run).map_err(value)
    }
    #[getter]
    fn path(&self) -> PathBuf {
        self.dir.clone()
    }

    /// Actions for a batch of observations (`[B, obs]`, float64), clipped to the robot's action
    /// space: the mean when `deterministic`, else a Gaussian sample from the policy's own
    /// generator. Returns float32 `[B * act]` (the caller reshapes).
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArrayDyn<'py, f64>,
        deterministic: bool,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let d = self.obs_dim();
        if obs.ndim() != 2 || obs.shape()[1] != d {
            return Err(value(format!(
                "observations must have shape (batch, {d}) for this policy, got {:?}",
                obs.shape()
            )));
        }
        let flat: Vec<f64> = obs.as_array().iter().copied().collect();
        if let Some((i, x)) = flat.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(value(format!(
                "observation entry {i} is {x}; observations must be finite"
            )));
        }
        let out = self
            .expert
            .frozen(self.space.clone())
            .act(&flat, &mut self.rng, deterministic)
            .map_err(value)?;
        let out: Vec<f32> = out.iter().map(|&x| x as f32).collect();
        Ok(PyArray1::from_vec(py, out))
    }
}
