//! The robot families, their configuration spaces, and robot sampling (the ball B).
use crate::errors::value;
use irgail_core::Env;
use irgail_robots::sampling::Ball;
use irgail_robots::{keypoints, Family, ObsMode, RobotConfig, RobotEnv};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

/// A family from its name (`hopper`) or Gymnasium id (`Hopper-v5`).
pub fn family(name: &str) -> PyResult<Family> {
    name.parse().map_err(value)
}

/// A configuration from Python: `None` (Gymnasium's robot), a `"name=value,..."` string, a
/// `{name: value}` dict (missing names stay 1.0) or a full sequence of factors.
pub fn config(family: Family, obj: Option<&Bound<'_, PyAny>>) -> PyResult<RobotConfig> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(RobotConfig::default_for(family));
    };
    if let Ok(text) = obj.downcast::<PyString>() {
        return RobotConfig::parse(family, &text.to_cow()?).map_err(value);
    }
    if let Ok(dict) = obj.downcast::<PyDict>() {
        let mut items = Vec::new();
        for (k, v) in dict.iter() {
            let name: String = k.extract().map_err(|_| {
                value(format!(
                    "configuration keys must be parameter names ({}), got {k}",
                    family.param_names()
                ))
            })?;
            let x: f64 = v.extract().map_err(|_| {
                value(format!(
                    "configuration value of '{name}' must be a number, got {v}"
                ))
            })?;
            items.push(format!("{name}={x}"));
        }
        return RobotConfig::parse(family, &items.join(",")).map_err(value);
    }
    let values: Vec<f64> = obj.extract().map_err(|_| {
        value(format!(
            "a configuration is a dict {{name: factor}}, a 'name=value,...' string or a sequence of {} factors ({}); got {obj}",
            family.params().len(),
            family.param_names()
        ))
    })?;
    RobotConfig::new(family, values).map_err(value)
}

/// A configuration as a `{name: factor}` dict.
pub fn config_dict<'py>(py: Python<'py>, c: &RobotConfig) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (p, v) in c.family().params().iter().zip(c.values()) {
        d.set_item(p.name, v)?;
    }
    Ok(d)
}

/// Every family: name, Gymnasium id, parameters with their ranges, observation and action sizes,
/// keypoint names.
#[pyfunction]
pub fn families(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let out = PyList::empty(py);
    for f in Family::ALL {
        let env = RobotEnv::new(&RobotConfig::default_for(f), ObsMode::Angle).map_err(value)?;
        let d = PyDict::new(py);
        d.set_item("name", f.name())?;
        d.set_item("gym_id", f.gym_id())?;
        let params = PyList::empty(py);
        for p in f.params() {
            let pd = PyDict::new(py);
            pd.set_item("name", p.name)?;
            pd.set_item("low", p.low)?;
            pd.set_item("high", p.high)?;
            pd.set_item("doc", p.doc)?;
            params.append(pd)?;
        }
        d.set_item("params", params)?;
        d.set_item("obs_dim_angle", env.obs_dim())?;
        d.set_item("obs_dim_keypoint", keypoints::obs_dim(f))?;
        d.set_item("act_dim", env.act_dim())?;
        d.set_item("keypoints", keypoints::names(f).to_vec())?;
        out.append(d)?;
    }
    Ok(out)
}

/// `n` robots of `family` drawn with `seed` from the protocol's regions in normalised
/// coordinates: `inside` the ball B (training robots, interpolation targets), `outside` it
/// (extrapolation targets), `outside_spread` (extrapolation targets spread over directions) or
/// the whole `space`. Returns `{name: factor}` dicts.
#[pyfunction]
#[pyo3(signature = (family, n, seed=0, region="inside"))]
pub fn sample_configs<'py>(
    py: Python<'py>,
    family: &str,
    n: usize,
    seed: u64,
    region: &str,
) -> PyResult<Bound<'py, PyList>> {
    let f = self::family(family)?;
    let ball = Ball::default_for(f);
    let configs = match region {
        "inside" => ball.sample_inside(f, n, seed),
        "outside" => ball.sample_outside(f, n, seed),
        "outside_spread" => ball.sample_outside_spread(f, n, seed),
        "space" => Ball::sample_space(f, n, seed),
        other => {
            return Err(value(format!(
                "unknown region '{other}'; valid: inside, outside, outside_spread, space"
            )))
        }
    }
    .map_err(value)?;
    let out = PyList::empty(py);
    for c in &configs {
        out.append(config_dict(py, c)?)?;
    }
    Ok(out)
}
