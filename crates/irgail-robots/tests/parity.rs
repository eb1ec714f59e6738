//! Replays reference traces recorded from Gymnasium 1.4.0's own v5 environments on MuJoCo 3.17.0
//! (`tools/parity/record.sh`) and checks, at the default configuration, that the compiled model
//! equals Gymnasium's and that observations, rewards and termination flags agree step by step.
use flate2::read::GzDecoder;
use irgail_core::Env;
use irgail_robots::{Family, ObsMode, RobotConfig, RobotEnv, RobotState};
use serde_json::Value;

fn load(family: Family) -> Value {
    let path = format!(
        "{}/tests/data/parity/{}.json.gz",
        env!("CARGO_MANIFEST_DIR"),
        family.name()
    );
    let file = std::fs::File::open(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_reader(GzDecoder::new(file)).expect("trace is gzip JSON")
}

fn floats(v: &Value) -> Vec<f64> {
    fn walk(v: &Value, out: &mut Vec<f64>) {
        match v {
            Value::Array(a) => a.iter().for_each(|x| walk(x, out)),
            Value::Bool(b) => out.push(f64::from(u8::from(*b))),
            x => out.push(x.as_f64().expect("number")),
        }
    }
    let mut out = Vec::new();
    walk(v, &mut out);
    out
}

/// A raw model array as a slice (`n` rows of `width` numbers).
macro_rules! raw {
    ($m:expr, $field:ident, $n:expr, $width:expr) => {{
        // SAFETY: MuJoCo allocates `n * width` entries for this field.
        unsafe { std::slice::from_raw_parts($m.$field, ($n as usize) * $width) }
            .iter()
            .map(|&x| x as f64)
            .collect::<Vec<f64>>()
    }};
}

/// Like [`raw!`] for integer and boolean fields.
macro_rules! raw_int {
    ($m:expr, $field:ident, $n:expr, $width:expr) => {{
        // SAFETY: MuJoCo allocates `n * width` entries for this field.
        unsafe { std::slice::from_raw_parts($m.$field, ($n as usize) * $width) }
            .iter()
            .map(|&x| x as i64 as f64)
            .collect::<Vec<f64>>()
    }};
}

fn assert_close(what: &str, ours: &[f64], theirs: &[f64], rel: f64) {
    assert_eq!(
        ours.len(),
        theirs.len(),
        "{what}: length {} vs Gymnasium {}",
        ours.len(),
        theirs.len()
    );
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        let tol = rel * b.abs().max(1.0);
        assert!(
            (a - b).abs() <= tol,
            "{what}[{i}]: ours {a:e}, Gymnasium {b:e}"
        );
    }
}

fn check_model(family: Family, reference: &Value) {
    let env = RobotEnv::new(&RobotConfig::default_for(family), ObsMode::Angle).unwrap();
    let m = env.model().ffi();
    let r = &reference["model"];
    for key in ["nq", "nv", "nu", "nbody", "ngeom", "njnt"] {
        let ours = match key {
            "nq" => m.nq,
            "nv" => m.nv,
            "nu" => m.nu,
            "nbody" => m.nbody,
            "ngeom" => m.ngeom,
            _ => m.njnt,
        };
        assert_eq!(ours, r[key].as_i64().unwrap(), "{family}: {key}");
    }
    let (nb, ng, nj, nv, nu, nq) = (m.nbody, m.ngeom, m.njnt, m.nv, m.nu, m.nq);
    let fields: Vec<(&str, Vec<f64>)> = vec![
        ("body_mass", raw!(m, body_mass, nb, 1)),
        ("body_inertia", raw!(m, body_inertia, nb, 3)),
        ("body_pos", raw!(m, body_pos, nb, 3)),
        ("body_quat", raw!(m, body_quat, nb, 4)),
        ("body_ipos", raw!(m, body_ipos, nb, 3)),
        ("body_iquat", raw!(m, body_iquat, nb, 4)),
        ("body_parentid", raw!(m, body_parentid, nb, 1)),
        ("geom_type", raw!(m, geom_type, ng, 1)),
        ("geom_bodyid", raw!(m, geom_bodyid, ng, 1)),
        ("geom_size", raw!(m, geom_size, ng, 3)),
        ("geom_pos", raw!(m, geom_pos, ng, 3)),
        ("geom_quat", raw!(m, geom_quat, ng, 4)),
        ("geom_friction", raw!(m, geom_friction, ng, 3)),
        ("geom_contype", raw!(m, geom_contype, ng, 1)),
        ("geom_conaffinity", raw!(m, geom_conaffinity, ng, 1)),
        ("geom_condim", raw!(m, geom_condim, ng, 1)),
        ("geom_margin", raw!(m, geom_margin, ng, 1)),
        ("geom_solimp", raw!(m, geom_solimp, ng, 5)),
        ("geom_solref", raw!(m, geom_solref, ng, 2)),
        ("jnt_type", raw!(m, jnt_type, nj, 1)),
        ("jnt_bodyid", raw!(m, jnt_bodyid, nj, 1)),
        ("jnt_pos", raw!(m, jnt_pos, nj, 3)),
        ("jnt_axis", raw!(m, jnt_axis, nj, 3)),
        ("jnt_range", raw!(m, jnt_range, nj, 2)),
        ("jnt_limited", raw_int!(m, jnt_limited, nj, 1)),
        ("jnt_stiffness", raw!(m, jnt_stiffness, nj, 1)),
        ("jnt_margin", raw!(m, jnt_margin, nj, 1)),
        ("qpos0", raw!(m, qpos0, nq, 1)),
        ("qpos_spring", raw!(m, qpos_spring, nq, 1)),
        ("dof_armature", raw!(m, dof_armature, nv, 1)),
        ("dof_damping", raw!(m, dof_damping, nv, 1)),
        ("actuator_ctrlrange", raw!(m, actuator_ctrlrange, nu, 2)),
        (
            "actuator_ctrllimited",
            raw_int!(m, actuator_ctrllimited, nu, 1),
        ),
    ];
    for (name, ours) in &fields {
        assert_close(
            &format!("{family}: {name}"),
            ours,
            &floats(&r[*name]),
            1e-12,
        );
    }
    let gear: Vec<f64> = raw!(m, actuator_gear, nu, 6)
        .chunks(6)
        .map(|g| g[0])
        .collect();
    assert_close(
        &format!("{family}: actuator_gear"),
        &gear,
        &floats(&r["actuator_gear"]),
        0.0,
    );
    let o = &m.opt;
    let opt = &r["opt"];
    let ours_opt = [
        o.timestep,
        o.gravity[0],
        o.gravity[1],
        o.gravity[2],
        o.density,
        o.viscosity,
        o.integrator as f64,
        o.solver as f64,
        o.iterations as f64,
        o.tolerance,
        o.ls_iterations as f64,
        o.cone as f64,
        o.impratio,
        o.jacobian as f64,
        o.noslip_iterations as f64,
        o.disableflags as f64,
        o.enableflags as f64,
    ];
    let theirs: Vec<f64> = [
        "timestep",
        "gravity",
        "density",
        "viscosity",
        "integrator",
        "solver",
        "iterations",
        "tolerance",
    ]
    .iter()
    .chain(&[
        "ls_iterations",
        "cone",
        "impratio",
        "jacobian",
        "noslip_iterations",
        "disableflags",
        "enableflags",
    ])
    .flat_map(|k| floats(&opt[*k]))
    .collect();
    assert_close(&format!("{family}: opt"), &ours_opt, &theirs, 0.0);
    assert_close(
        &format!("{family}: total mass"),
        &[env.model().totalmass()],
        &floats(&r["totals"]["mass"]),
        1e-12,
    );
}

/// Replays every episode; returns (max |Δobs|, max |Δreward|) over the compared steps.
fn replay(family: Family, reference: &Value, compare_steps: usize) -> (f64, f64) {
    let mut env = RobotEnv::new(&RobotConfig::default_for(family), ObsMode::Angle).unwrap();
    let (mut max_obs, mut max_rew) = (0.0f64, 0.0f64);
    for trace in reference["traces"].as_array().unwrap() {
        let policy = trace["policy"].as_str().unwrap();
        let mut step_index = 0usize;
        for (e, ep) in trace["episodes"].as_array().unwrap().iter().enumerate() {
            let state = RobotState {
                qpos: floats(&ep["qpos0"]),
                qvel: floats(&ep["qvel0"]),
            };
            let obs0 = env.set_state(&state).unwrap();
            assert_close(
                &format!("{family}/{policy} ep {e} obs0"),
                &obs0,
                &floats(&ep["obs0"]),
                1e-9,
            );
            let actions = ep["actions"].as_array().unwrap();
            for (t, a) in actions.iter().enumerate() {
                let s = env.step(&floats(a)).unwrap();
                let where_ = format!("{family}/{policy} ep {e} step {t}");
                assert_eq!(
                    s.terminated,
                    ep["terminated"][t].as_bool().unwrap(),
                    "{where_}: terminated"
                );
                assert_eq!(
                    s.truncated,
                    ep["truncated"][t].as_bool().unwrap(),
                    "{where_}: truncated"
                );
                assert!(!s.info.unstable, "{where_}: unstable");
                if step_index < compare_steps {
                    let theirs = floats(&ep["obs"][t]);
                    let d = s
                        .obs
                        .iter()
                        .zip(&theirs)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max);
                    let dr = (s.reward - ep["rewards"][t].as_f64().unwrap()).abs();
                    assert!(
                        d <= 1e-6,
                        "{where_}: obs differ by {d:e}\nours   {:?}\ntheirs {theirs:?}",
                        s.obs
                    );
                    assert!(dr <= 1e-6, "{where_}: reward differs by {dr:e}");
                    let sum: f64 = s.info.terms.iter().map(|t| t.value).sum();
                    assert!(
                        (sum - s.reward).abs() < 1e-9,
                        "{where_}: reward terms sum to {sum}, reward {}",
                        s.reward
                    );
                    max_obs = max_obs.max(d);
                    max_rew = max_rew.max(dr);
                }
                step_index += 1;
            }
        }
        assert_eq!(
            step_index, 1000,
            "{family}/{policy}: the trace holds 1000 steps"
        );
    }
    eprintln!("{family}: max |Δobs| {max_obs:e}, max |Δreward| {max_rew:e} over {compare_steps} steps per policy");
    (max_obs, max_rew)
}

fn parity(family: Family, compare_steps: usize) {
    let reference = load(family);
    check_model(family, &reference);
    replay(family, &reference, compare_steps);
}

#[test]
fn inverted_pendulum_matches_gymnasium() {
    parity(Family::InvertedPendulum, 1000);
}

#[test]
fn inverted_double_pendulum_matches_gymnasium() {
    parity(Family::InvertedDoublePendulum, 1000);
}

#[test]
fn swimmer_matches_gymnasium() {
    parity(Family::Swimmer, 1000);
}

#[test]
fn half_cheetah_matches_gymnasium() {
    parity(Family::HalfCheetah, 1000);
}

#[test]
fn hopper_matches_gymnasium() {
    parity(Family::Hopper, 1000);
}

#[test]
fn walker2d_matches_gymnasium() {
    parity(Family::Walker2d, 1000);
}
