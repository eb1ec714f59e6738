//! [`RobotEnv`]: one robot instance as a Gymnasium-v5 environment.
use crate::mjcf::{self, Derived};
use crate::task::{self, PostStep};
use crate::{keypoints, Family, RobotConfig, RobotError};
use irgail_core::error::{check_action, check_state};
use irgail_core::{BoxSpace, Env, EnvError, Step, StepInfo, TIME_LIMIT};
use mujoco_rs::mujoco_c;
use mujoco_rs::prelude::{MjData, MjModel, MjtObjBase};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// Which observation the environment returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObsMode {
    /// Gymnasium v5's default observation (joint angles and velocities), exactly.
    Angle,
    /// Link end points and their velocities (see [`crate::keypoints`]).
    Keypoint,
}

impl std::str::FromStr for ObsMode {
    type Err = RobotError;
    fn from_str(s: &str) -> Result<Self, RobotError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "angle" | "a" => Ok(ObsMode::Angle),
            "keypoint" | "k" => Ok(ObsMode::Keypoint),
            _ => Err(RobotError::UnknownObsMode(s.to_string())),
        }
    }
}

impl std::fmt::Display for ObsMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ObsMode::Angle => "angle",
            ObsMode::Keypoint => "keypoint",
        })
    }
}

/// A full simulation state (`{"qpos": [...], "qvel": [...]}` in JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotState {
    /// Generalised positions (MuJoCo's `qpos`).
    pub qpos: Vec<f64>,
    /// Generalised velocities (MuJoCo's `qvel`).
    pub qvel: Vec<f64>,
}

/// What [`RobotEnv`]'s [`Env::snapshot`] saves: MuJoCo's `mjSTATE_INTEGRATION` (everything
/// `mj_step` reads: time, qpos, qvel, act, ctrl, applied forces, the solver's warm start, …), the
/// reset generator (as its JSON text: its 128-bit words do not fit JSON numbers), the episode's
/// step count and the current observation, with the robot they belong to.
#[derive(Serialize, Deserialize)]
struct Snapshot {
    /// The robot it was taken from (`family: name=value,...` and the observation mode): a
    /// snapshot restores only into the same robot.
    robot: String,
    physics: Vec<f64>,
    rng: String,
    elapsed: usize,
    obs: Vec<f64>,
}

/// MuJoCo's state signature for a bit-exact continuation of `mj_step`.
const INTEGRATION: u32 = mujoco_c::mjtState::mjSTATE_INTEGRATION as u32;

/// How a family's reset perturbs `init_qpos`/`init_qvel` (Gymnasium v5's `reset_model`): qpos
/// first, then qvel, each drawn for all coordinates at once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResetNoise {
    /// qpos += U(−scale, scale).
    pub scale: f64,
    /// qvel += scale·N(0, 1) when true, U(−scale, scale) otherwise.
    pub normal_qvel: bool,
}

fn reset_noise(family: Family) -> ResetNoise {
    match family {
        Family::InvertedPendulum => ResetNoise {
            scale: 0.01,
            normal_qvel: false,
        },
        Family::InvertedDoublePendulum => ResetNoise {
            scale: 0.1,
            normal_qvel: true,
        },
        Family::Hopper | Family::Walker2d => ResetNoise {
            scale: 5e-3,
            normal_qvel: false,
        },
        Family::Swimmer => ResetNoise {
            scale: 0.1,
            normal_qvel: false,
        },
        Family::HalfCheetah => ResetNoise {
            scale: 0.1,
            normal_qvel: true,
        },
    }
}

/// Warnings after which MuJoCo has reset or given up on the state: the episode is ended.
const UNSTABLE_WARNINGS: [mujoco_c::mjtWarning; 3] = [
    mujoco_c::mjtWarning::mjWARN_BADQPOS,
    mujoco_c::mjtWarning::mjWARN_BADQVEL,
    mujoco_c::mjtWarning::mjWARN_BADQACC,
];

/// One robot instance, stepped with Gymnasium v5's semantics (including the 1000-step limit).
///
/// An env that was never seeded uses seed 0, so that runs are deterministic.
pub struct RobotEnv {
    config: RobotConfig,
    mode: ObsMode,
    derived: Derived,
    data: MjData<Box<MjModel>>,
    kp_sites: Vec<usize>,
    tip_site: Option<usize>,
    init_qpos: Vec<f64>,
    noise: ResetNoise,
    rng: Pcg64,
    elapsed: usize,
    obs_space: BoxSpace,
    act_space: BoxSpace,
    last_obs: Vec<f64>,
    dt: f64,
}

fn compile(family: Family, xml: &str) -> Result<MjModel, RobotError> {
    MjModel::from_xml_string(xml).map_err(|e| RobotError::Compile {
        family: family.name(),
        message: format!("{e:?}"),
    })
}

/// Multiplies body masses and inertias by `k` and recomputes the model's derived constants,
/// as `mj_setTotalmass` followed by `mj_setConst` does.
fn scale_masses(model: &mut MjModel, k: f64) {
    // SAFETY: the pointers and sizes come from the model itself; the data made here is used for
    // mj_setConst only and freed right after.
    unsafe {
        let m = model.ffi_mut();
        let nbody = m.nbody as usize;
        for i in 1..nbody {
            *m.body_mass.add(i) *= k;
            for j in 0..3 {
                *m.body_inertia.add(3 * i + j) *= k;
            }
        }
        let d = mujoco_c::mj_makeData(m);
        mujoco_c::mj_setConst(m, d);
        mujoco_c::mj_deleteData(d);
    }
}

impl RobotEnv {
    /// Builds the robot `config` observed in `mode`.
    pub fn new(config: &RobotConfig, mode: ObsMode) -> Result<Self, RobotError> {
        let family = config.family();
        let mjcf::Mjcf { xml, derived } = mjcf::generate(config)?;
        let mut model = compile(family, &xml)?;
        if let Derived::HalfCheetah { mass_scale } = derived {
            scale_masses(&mut model, mass_scale);
        }
        let site = |name: &str| {
            model
                .name_to_id(MjtObjBase::mjOBJ_SITE, name)
                .ok_or_else(|| RobotError::Compile {
                    family: family.name(),
                    message: format!("generated model lacks site '{name}'"),
                })
        };
        let kp_sites = keypoints::names(family)
            .iter()
            .map(|n| site(&format!("kp_{n}")))
            .collect::<Result<Vec<_>, _>>()?;
        let tip_site = if family == Family::InvertedDoublePendulum {
            Some(site("tip")?)
        } else {
            None
        };
        let init_qpos = model.qpos0().to_vec();
        let (low, high): (Vec<f64>, Vec<f64>) = model
            .actuator_ctrlrange()
            .iter()
            .map(|r| (r[0], r[1]))
            .unzip();
        let dt = model.opt().timestep * family.frame_skip() as f64;
        let data = MjData::new(Box::new(model));
        let mut env = Self {
            config: config.clone(),
            mode,
            derived,
            data,
            kp_sites,
            tip_site,
            init_qpos,
            noise: reset_noise(family),
            rng: Pcg64::seed_from_u64(0),
            elapsed: 0,
            obs_space: BoxSpace::unbounded(0),
            act_space: BoxSpace::new(low, high),
            last_obs: Vec::new(),
            dt,
        };
        env.data.forward();
        env.last_obs = env.observe(0.0);
        env.obs_space = BoxSpace::unbounded(env.last_obs.len());
        Ok(env)
    }

    /// The robot instance.
    pub fn config(&self) -> &RobotConfig {
        &self.config
    }
    /// The family.
    pub fn family(&self) -> Family {
        self.config.family()
    }
    /// The observation mode.
    pub fn mode(&self) -> ObsMode {
        self.mode
    }
    /// The compiled MuJoCo model.
    pub fn model(&self) -> &MjModel {
        self.data.model()
    }
    /// The simulation data (read-only).
    pub fn data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }
    /// The configuration-dependent constants (termination thresholds, mass scaling).
    pub fn derived(&self) -> &Derived {
        &self.derived
    }
    /// Environment time step in seconds (`timestep · frame_skip`).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Steps taken since the last reset.
    pub fn elapsed_steps(&self) -> usize {
        self.elapsed
    }
    /// The default start state (before reset noise): `qpos0` and zero velocities.
    pub fn init_state(&self) -> RobotState {
        RobotState {
            qpos: self.init_qpos.clone(),
            qvel: vec![0.0; self.data.qvel().len()],
        }
    }

    /// The family's reset noise (what `reset` adds to [`RobotEnv::init_state`]).
    pub fn reset_noise(&self) -> ResetNoise {
        self.noise
    }

    /// The current state.
    pub fn state(&self) -> RobotState {
        RobotState {
            qpos: self.data.qpos().to_vec(),
            qvel: self.data.qvel().to_vec(),
        }
    }

    /// Starts an episode from exactly this state (Gymnasium's `reset` then `set_state`);
    /// returns its observation.
    pub fn set_state(&mut self, state: &RobotState) -> Result<Vec<f64>, RobotError> {
        check_state("qpos", &state.qpos, self.data.qpos().len())?;
        check_state("qvel", &state.qvel, self.data.qvel().len())?;
        self.data.reset();
        self.data.qpos_mut().copy_from_slice(&state.qpos);
        self.data.qvel_mut().copy_from_slice(&state.qvel);
        self.data.forward();
        self.elapsed = 0;
        self.last_obs = self.observe(0.0);
        Ok(self.last_obs.clone())
    }

    /// The observation of the current state. `qfrc0` is the constraint force InvertedDoublePendulum
    /// reports (read right after `mj_step`, as Gymnasium does).
    fn observe(&mut self, qfrc0: f64) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.obs_space.dim());
        match self.mode {
            ObsMode::Angle => task::angle_obs(
                &self.derived,
                self.data.qpos(),
                self.data.qvel(),
                qfrc0,
                &mut out,
            ),
            ObsMode::Keypoint => self.keypoint_obs(&mut out),
        }
        out
    }

    fn keypoint_obs(&mut self, out: &mut Vec<f64>) {
        let family = self.family();
        // mj_step leaves kinematics from its last internal stage; recompute positions and
        // velocities for the returned state. The next mj_step recomputes everything anyway.
        // SAFETY: model and data belong together; these functions only write derived fields.
        unsafe {
            let m = self.data.model().ffi() as *const _;
            let d = self.data.ffi_mut() as *mut _;
            mujoco_c::mj_kinematics(m, d);
            mujoco_c::mj_comPos(m, d);
            mujoco_c::mj_comVel(m, d);
        }
        let [a0, a1] = keypoints::plane_axes(family);
        let [r0, r1] = keypoints::relative_axes(family);
        let root = self.data.xpos()[1];
        let (o0, o1) = (
            if r0 { root[a0] } else { 0.0 },
            if r1 { root[a1] } else { 0.0 },
        );
        let xpos = self.data.site_xpos();
        for &s in &self.kp_sites {
            out.push(xpos[s][a0] - o0);
            out.push(xpos[s][a1] - o1);
        }
        for &s in &self.kp_sites {
            let mut v = [0.0f64; 6];
            // SAFETY: `s` is a valid site id and `v` holds the 6 numbers MuJoCo writes.
            unsafe {
                mujoco_c::mj_objectVelocity(
                    self.data.model().ffi(),
                    self.data.ffi(),
                    MjtObjBase::mjOBJ_SITE as i32,
                    s as i32,
                    &mut v,
                    0,
                );
            }
            out.push(v[3 + a0]);
            out.push(v[3 + a1]);
        }
    }

    /// `family: name=value,... (mode observations)`: what a snapshot must come from.
    fn identity(&self) -> String {
        format!(
            "{}: {} ({} observations)",
            self.family().name(),
            self.config,
            self.mode
        )
    }

    fn warning_count(&self) -> i64 {
        let w = self.data.warning();
        UNSTABLE_WARNINGS
            .iter()
            .map(|&k| w[k as usize].number as i64)
            .sum()
    }
}

impl Env for RobotEnv {
    fn observation_space(&self) -> &BoxSpace {
        &self.obs_space
    }

    fn action_space(&self) -> &BoxSpace {
        &self.act_space
    }

    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        if let Some(s) = seed {
            self.rng = Pcg64::seed_from_u64(s);
        }
        let ResetNoise { scale, normal_qvel } = self.noise;
        let qpos: Vec<f64> = self
            .init_qpos
            .iter()
            .map(|q| q + self.rng.random_range(-scale..scale))
            .collect();
        let nv = self.data.qvel().len();
        let qvel: Vec<f64> = (0..nv)
            .map(|_| {
                if normal_qvel {
                    scale * self.rng.sample::<f64, _>(StandardNormal)
                } else {
                    self.rng.random_range(-scale..scale)
                }
            })
            .collect();
        self.set_state(&RobotState { qpos, qvel })
            .expect("reset noise keeps the state finite and sized")
    }

    fn step(&mut self, action: &[f64]) -> Result<Step, EnvError> {
        check_action(action, self.act_space.dim())?;
        let x_before = self.data.qpos()[0];
        let warnings_before = self.warning_count();
        self.data.ctrl_mut().copy_from_slice(action);
        for _ in 0..self.family().frame_skip() {
            self.data.step();
        }
        // Read what Gymnasium reads right after the loop, before anything recomputes kinematics.
        let tip = self.tip_site.map_or([0.0; 3], |s| self.data.site_xpos()[s]);
        let qfrc0 = self.data.qfrc_constraint()[0];
        self.elapsed += 1;
        let time_limit = self.elapsed >= TIME_LIMIT;
        let finite = self
            .data
            .qpos()
            .iter()
            .chain(self.data.qvel())
            .all(|x| x.is_finite());
        let unstable = !finite || self.warning_count() > warnings_before;
        if !finite {
            let terminated = self.family() == Family::InvertedPendulum;
            let info = StepInfo {
                terms: Vec::new(),
                unstable: true,
            };
            return Ok(Step {
                obs: self.last_obs.clone(),
                reward: 0.0,
                terminated,
                truncated: true,
                info,
            });
        }
        let post = PostStep {
            qpos: self.data.qpos(),
            qvel: self.data.qvel(),
            x_before,
            dt: self.dt,
            action,
            tip,
        };
        let out = task::outcome(&self.derived, &post);
        let obs = self.observe(qfrc0);
        self.last_obs.clone_from(&obs);
        Ok(Step {
            obs,
            reward: out.reward,
            terminated: out.terminated,
            truncated: time_limit || unstable,
            info: StepInfo {
                terms: out.terms,
                unstable,
            },
        })
    }

    fn snapshot(&self) -> Option<serde_json::Value> {
        let snap = Snapshot {
            robot: self.identity(),
            physics: self.data.state(INTEGRATION).into_vec(),
            rng: serde_json::to_string(&self.rng).expect("a PCG state serialises"),
            elapsed: self.elapsed,
            obs: self.last_obs.clone(),
        };
        serde_json::to_value(snap).ok()
    }

    fn restore(&mut self, snapshot: &serde_json::Value) -> Result<Vec<f64>, EnvError> {
        let family = self.family().name();
        let bad = |e: serde_json::Error| EnvError::Snapshot(format!("{family}: {e}"));
        let snap: Snapshot = serde_json::from_value(snapshot.clone()).map_err(bad)?;
        if snap.robot != self.identity() {
            return Err(EnvError::Snapshot(format!(
                "it was taken from {}, this environment is {}",
                snap.robot,
                self.identity()
            )));
        }
        let size = self.model().state_size(INTEGRATION);
        if snap.physics.len() != size || snap.obs.len() != self.obs_space.dim() {
            return Err(EnvError::Snapshot(format!(
                "{family}: {} physics values and an observation of {}, this robot has {size} and {} ({})",
                snap.physics.len(),
                snap.obs.len(),
                self.obs_space.dim(),
                self.config
            )));
        }
        // Non-finite values cannot be in one: JSON has none (serde writes them as null, which
        // the parse above refuses).
        let rng = serde_json::from_str(&snap.rng).map_err(bad)?;
        self.data.reset();
        self.data
            .set_state(&snap.physics, INTEGRATION)
            .map_err(|e| EnvError::Snapshot(format!("{family}: {e}")))?;
        self.rng = rng;
        self.elapsed = snap.elapsed;
        self.last_obs = snap.obs;
        Ok(self.last_obs.clone())
    }
}
