//! One robot instance for Python: set a state, step, render. The Gymnasium `Env` around it (and
//! the reset noise drawn from Gymnasium's `np_random`) is `python/irgail/envs.py`.
use crate::errors::value;
use crate::families;
use irgail_core::{Env, Step};
use irgail_robots::{render, ObsMode, RobotEnv, RobotState};
use numpy::{PyArray1, PyArray3, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A 1-D float64 array's values, or a `ValueError` naming the expected size.
pub fn vector(a: &PyReadonlyArrayDyn<'_, f64>, what: &str, dim: usize) -> PyResult<Vec<f64>> {
    if a.ndim() != 1 {
        return Err(value(format!(
            "{what} must be a 1-D array of {dim} values, got shape {:?}",
            a.shape()
        )));
    }
    Ok(a.as_array().iter().copied().collect())
}

/// The reward terms and the instability flag as Gymnasium's `info` dict.
pub fn info_dict<'py>(py: Python<'py>, s: &Step) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for t in &s.info.terms {
        d.set_item(t.name, t.value)?;
    }
    d.set_item("unstable", s.info.unstable)?;
    Ok(d)
}

/// One robot instance (`family`, `config`) observed in `obs` mode (`angle` or `keypoint`).
#[pyclass(module = "irgail._native", unsendable)]
pub struct NativeEnv {
    pub(crate) env: RobotEnv,
}

#[pymethods]
impl NativeEnv {
    #[new]
    #[pyo3(signature = (family, config=None, obs="angle"))]
    fn new(family: &str, config: Option<&Bound<'_, PyAny>>, obs: &str) -> PyResult<Self> {
        let f = families::family(family)?;
        let c = families::config(f, config)?;
        let mode: ObsMode = obs.parse().map_err(value)?;
        Ok(Self {
            env: RobotEnv::new(&c, mode).map_err(value)?,
        })
    }

    /// The family's name.
    #[getter]
    fn family(&self) -> &'static str {
        self.env.family().name()
    }
    /// The configuration as `{name: factor}`.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        families::config_dict(py, self.env.config())
    }
    /// `angle` or `keypoint`.
    #[getter]
    fn obs_mode(&self) -> String {
        self.env.mode().to_string()
    }
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }
    #[getter]
    fn act_low<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.env.action_space().low)
    }
    #[getter]
    fn act_high<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.env.action_space().high)
    }
    /// Environment step length in seconds.
    #[getter]
    fn dt(&self) -> f64 {
        self.env.dt()
    }
    #[getter]
    fn nq(&self) -> usize {
        self.env.init_state().qpos.len()
    }
    #[getter]
    fn nv(&self) -> usize {
        self.env.init_state().qvel.len()
    }
    /// The model's `qpos0` (Gymnasium's `init_qpos`).
    #[getter]
    fn init_qpos<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.env.init_state().qpos)
    }
    /// `(scale, normal_qvel)`: Gymnasium v5's reset noise of this family.
    #[getter]
    fn reset_noise(&self) -> (f64, bool) {
        let n = self.env.reset_noise();
        (n.scale, n.normal_qvel)
    }
    /// Steps since the last `set_state` (the episode is truncated at 1000).
    #[getter]
    fn elapsed_steps(&self) -> usize {
        self.env.elapsed_steps()
    }
    /// The generated MJCF.
    fn mjcf(&self) -> PyResult<String> {
        Ok(irgail_robots::mjcf::generate(self.env.config())
            .map_err(value)?
            .xml)
    }

    /// Starts an episode from exactly `(qpos, qvel)`; returns its observation.
    fn set_state<'py>(
        &mut self,
        py: Python<'py>,
        qpos: PyReadonlyArrayDyn<'py, f64>,
        qvel: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let state = RobotState {
            qpos: vector(&qpos, "qpos", self.nq())?,
            qvel: vector(&qvel, "qvel", self.nv())?,
        };
        let obs = self.env.set_state(&state).map_err(value)?;
        Ok(PyArray1::from_vec(py, obs))
    }

    /// `(qpos, qvel)` now.
    fn state<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let s = self.env.state();
        (
            PyArray1::from_vec(py, s.qpos),
            PyArray1::from_vec(py, s.qvel),
        )
    }

    /// The simulation's whole state as JSON text: MuJoCo's `mjSTATE_INTEGRATION` (everything
    /// `mj_step` reads, the solver's warm start included), the step count, the observation and
    /// the robot it belongs to.
    fn snapshot(&self) -> PyResult<String> {
        let snap = self
            .env
            .snapshot()
            .ok_or_else(|| value("this environment keeps no snapshots"))?;
        Ok(snap.to_string())
    }

    /// Puts the simulation back into a [`NativeEnv::snapshot`] of the same robot; returns the
    /// observation. The next steps are those that followed the snapshot, bit for bit.
    fn restore<'py>(
        &mut self,
        py: Python<'py>,
        snapshot: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let v: serde_json::Value = serde_json::from_str(snapshot)
            .map_err(|e| value(format!("a snapshot is JSON text: {e}")))?;
        let obs = self.env.restore(&v).map_err(value)?;
        Ok(PyArray1::from_vec(py, obs))
    }

    /// One step: `(obs, reward, terminated, truncated, info)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let a = vector(&action, "action", self.env.act_dim())?;
        let s = self.env.step(&a).map_err(value)?;
        let info = info_dict(py, &s)?;
        Ok((
            PyArray1::from_vec(py, s.obs),
            s.reward,
            s.terminated,
            s.truncated,
            info,
        ))
    }

    /// The current state drawn by the family's renderer: `uint8[H, W, 3]`.
    fn render<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let pm = render::render_current(&self.env);
        let (w, h) = (pm.width() as usize, pm.height() as usize);
        // Opaque image: the premultiplied RGBA bytes are the colours.
        let rgb: Vec<u8> = pm
            .data()
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        PyArray1::from_vec(py, rgb).reshape([h, w, 3])
    }
}
