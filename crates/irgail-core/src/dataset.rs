//! Transition datasets on disk: `safetensors` tensors plus a JSON header with the schema and the
//! provenance of every robot's data, readable from NumPy or PyTorch without this code:
//!
//! ```python
//! from safetensors import safe_open
//! import json
//! with safe_open("demos.safetensors", "np") as f:
//!     header = json.loads(f.metadata()["irgail"])
//!     s, a, c = f.get_tensor("s"), f.get_tensor("a"), f.get_tensor("c")
//! ```
//!
//! | tensor | dtype | shape | meaning |
//! |---|---|---|---|
//! | `s` | f32 | [N, obs] | observation s_t |
//! | `a` | f32 | [N, act] | action a_t (as sent to the env) |
//! | `s_next` | f32 | [N, obs] | observation after the step (before any reset) |
//! | `c` | f32 | [N, cfg] | configuration of the robot (factors) |
//! | `reward` | f32 | [N] | environment reward |
//! | `terminated`, `truncated` | u8 | [N] | episode flags of the step |
//! | `episode` | u32 | [N] | episode id (unique in the file) |
//! | `robot` | u32 | [N] | index into the header's `robots` |
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;
use thiserror::Error;

/// The current format version.
pub const FORMAT_VERSION: u32 = 1;

/// A problem with a dataset file or its contents.
#[derive(Debug, Error)]
pub enum DatasetError {
    /// The file cannot be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// The file is not a valid dataset (truncated, wrong tensors, wrong shapes, bad values).
    #[error("{path}: {why}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong.
        why: String,
    },
}

/// Where one robot's transitions came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotSource {
    /// Configuration factors of the robot (in the family's parameter order).
    pub config: Vec<f64>,
    /// `expert` (with `policy`) or `random`.
    pub policy_kind: String,
    /// The expert's run directory, if any.
    pub policy: Option<String>,
    /// Seed of the rollouts.
    pub seed: u64,
}

/// The JSON header: schema and provenance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetHeader {
    /// Format version ([`FORMAT_VERSION`]).
    pub version: u32,
    /// Robot family name.
    pub family: String,
    /// Observation mode name.
    pub obs_mode: String,
    /// Names of the configuration parameters (the columns of `c`).
    pub config_names: Vec<String>,
    /// One entry per robot id.
    pub robots: Vec<RobotSource>,
    /// What the dataset is for (free text), e.g. "expert demonstrations".
    pub purpose: String,
    /// Code version that wrote it.
    pub code_version: String,
}

/// Transitions, row-major.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Transitions {
    /// Observation dimension.
    pub obs_dim: usize,
    /// Action dimension.
    pub act_dim: usize,
    /// Configuration dimension.
    pub cfg_dim: usize,
    /// s_t, `[N, obs]`.
    pub s: Vec<f32>,
    /// a_t, `[N, act]`.
    pub a: Vec<f32>,
    /// s_{t+1}, `[N, obs]`.
    pub s_next: Vec<f32>,
    /// c, `[N, cfg]`.
    pub c: Vec<f32>,
    /// Rewards, `[N]`.
    pub reward: Vec<f32>,
    /// Terminated flags, `[N]`.
    pub terminated: Vec<bool>,
    /// Truncated flags, `[N]`.
    pub truncated: Vec<bool>,
    /// Episode ids, `[N]`.
    pub episode: Vec<u32>,
    /// Robot ids, `[N]`.
    pub robot: Vec<u32>,
}

impl Transitions {
    /// An empty set of the given dimensions.
    pub fn new(obs_dim: usize, act_dim: usize, cfg_dim: usize) -> Self {
        Self {
            obs_dim,
            act_dim,
            cfg_dim,
            ..Default::default()
        }
    }

    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.reward.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.reward.is_empty()
    }

    /// Appends one transition.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        s: &[f64],
        a: &[f64],
        s_next: &[f64],
        c: &[f64],
        reward: f64,
        terminated: bool,
        truncated: bool,
        episode: u32,
        robot: u32,
    ) {
        debug_assert!(
            s.len() == self.obs_dim && a.len() == self.act_dim && c.len() == self.cfg_dim
        );
        self.s.extend(s.iter().map(|&x| x as f32));
        self.a.extend(a.iter().map(|&x| x as f32));
        self.s_next.extend(s_next.iter().map(|&x| x as f32));
        self.c.extend(c.iter().map(|&x| x as f32));
        self.reward.push(reward as f32);
        self.terminated.push(terminated);
        self.truncated.push(truncated);
        self.episode.push(episode);
        self.robot.push(robot);
    }

    /// The rows `keep(i)` accepts, in order (ids unchanged).
    pub fn select(&self, keep: impl Fn(usize) -> bool) -> Transitions {
        let mut out = Transitions::new(self.obs_dim, self.act_dim, self.cfg_dim);
        let (o, a, c) = (self.obs_dim, self.act_dim, self.cfg_dim);
        for i in (0..self.len()).filter(|&i| keep(i)) {
            out.s.extend_from_slice(&self.s[i * o..(i + 1) * o]);
            out.a.extend_from_slice(&self.a[i * a..(i + 1) * a]);
            out.s_next
                .extend_from_slice(&self.s_next[i * o..(i + 1) * o]);
            out.c.extend_from_slice(&self.c[i * c..(i + 1) * c]);
            out.reward.push(self.reward[i]);
            out.terminated.push(self.terminated[i]);
            out.truncated.push(self.truncated[i]);
            out.episode.push(self.episode[i]);
            out.robot.push(self.robot[i]);
        }
        out
    }

    /// Appends all of `other` (same dimensions), shifting its episode and robot ids.
    pub fn extend(&mut self, other: &Transitions, episode_offset: u32, robot_offset: u32) {
        assert_eq!(
            (self.obs_dim, self.act_dim, self.cfg_dim),
            (other.obs_dim, other.act_dim, other.cfg_dim)
        );
        self.s.extend_from_slice(&other.s);
        self.a.extend_from_slice(&other.a);
        self.s_next.extend_from_slice(&other.s_next);
        self.c.extend_from_slice(&other.c);
        self.reward.extend_from_slice(&other.reward);
        self.terminated.extend_from_slice(&other.terminated);
        self.truncated.extend_from_slice(&other.truncated);
        self.episode
            .extend(other.episode.iter().map(|e| e + episode_offset));
        self.robot
            .extend(other.robot.iter().map(|r| r + robot_offset));
    }
}

/// A tensor as `safetensors` writes it: dtype, shape and little-endian bytes.
pub struct Raw {
    /// Element type.
    pub dtype: safetensors::Dtype,
    /// Shape.
    pub shape: Vec<usize>,
    /// Little-endian bytes.
    pub data: Vec<u8>,
}

impl Raw {
    /// An f32 tensor.
    pub fn f32(v: &[f32], shape: Vec<usize>) -> Self {
        Raw {
            dtype: safetensors::Dtype::F32,
            shape,
            data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }
}

impl safetensors::View for &Raw {
    fn dtype(&self) -> safetensors::Dtype {
        self.dtype
    }
    fn shape(&self) -> &[usize] {
        &self.shape
    }
    fn data(&self) -> std::borrow::Cow<'_, [u8]> {
        std::borrow::Cow::Borrowed(&self.data)
    }
    fn data_len(&self) -> usize {
        self.data.len()
    }
}

/// Writes `t` and `header` to `path` atomically (temp file + rename).
pub fn save(path: &Path, t: &Transitions, header: &DatasetHeader) -> Result<(), DatasetError> {
    let n = t.len();
    let tensors: Vec<(&str, Raw)> = vec![
        ("s", Raw::f32(&t.s, vec![n, t.obs_dim])),
        ("a", Raw::f32(&t.a, vec![n, t.act_dim])),
        ("s_next", Raw::f32(&t.s_next, vec![n, t.obs_dim])),
        ("c", Raw::f32(&t.c, vec![n, t.cfg_dim])),
        ("reward", Raw::f32(&t.reward, vec![n])),
        (
            "terminated",
            Raw {
                dtype: safetensors::Dtype::U8,
                shape: vec![n],
                data: t.terminated.iter().map(|&b| u8::from(b)).collect(),
            },
        ),
        (
            "truncated",
            Raw {
                dtype: safetensors::Dtype::U8,
                shape: vec![n],
                data: t.truncated.iter().map(|&b| u8::from(b)).collect(),
            },
        ),
        (
            "episode",
            Raw {
                dtype: safetensors::Dtype::U32,
                shape: vec![n],
                data: t.episode.iter().flat_map(|x| x.to_le_bytes()).collect(),
            },
        ),
        (
            "robot",
            Raw {
                dtype: safetensors::Dtype::U32,
                shape: vec![n],
                data: t.robot.iter().flat_map(|x| x.to_le_bytes()).collect(),
            },
        ),
    ];
    let meta = HashMap::from([(
        "irgail".to_string(),
        serde_json::to_string(header).expect("header serialises"),
    )]);
    let bytes = safetensors::tensor::serialize(tensors.iter().map(|(k, r)| (*k, r)), Some(meta))
        .map_err(|e| DatasetError::Invalid {
            path: path.display().to_string(),
            why: e.to_string(),
        })?;
    let tmp = path.with_extension("safetensors.tmp");
    let io = |source| DatasetError::Io {
        path: path.display().to_string(),
        source,
    };
    std::fs::write(&tmp, &bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// Reads and validates a dataset: every tensor present with its dtype, consistent shapes, the
/// header's dimensions and robot list, at least one transition, finite values.
pub fn load(path: &Path) -> Result<(Transitions, DatasetHeader), DatasetError> {
    let p = path.display().to_string();
    let bad = |why: String| DatasetError::Invalid {
        path: p.clone(),
        why,
    };
    let bytes = std::fs::read(path).map_err(|source| DatasetError::Io {
        path: p.clone(),
        source,
    })?;
    let (_, meta) = safetensors::SafeTensors::read_metadata(&bytes)
        .map_err(|e| bad(format!("not a valid safetensors file (truncated?): {e}")))?;
    let st = safetensors::SafeTensors::deserialize(&bytes)
        .map_err(|e| bad(format!("not a valid safetensors file (truncated?): {e}")))?;
    let header_text = meta
        .metadata()
        .as_ref()
        .and_then(|m| m.get("irgail"))
        .ok_or_else(|| bad("no 'irgail' header: not an irgail dataset".into()))?;
    let header: DatasetHeader =
        serde_json::from_str(header_text).map_err(|e| bad(format!("invalid header: {e}")))?;
    if header.version != FORMAT_VERSION {
        return Err(bad(format!(
            "format version {} (this program reads {FORMAT_VERSION})",
            header.version
        )));
    }
    let get =
        |name: &str, dtype: safetensors::Dtype| -> Result<(Vec<usize>, Vec<u8>), DatasetError> {
            let v = st
                .tensor(name)
                .map_err(|_| bad(format!("missing tensor '{name}'")))?;
            if v.dtype() != dtype {
                return Err(bad(format!(
                    "tensor '{name}' has dtype {:?}, expected {dtype:?}",
                    v.dtype()
                )));
            }
            Ok((v.shape().to_vec(), v.data().to_vec()))
        };
    let f = |b: &[u8]| {
        b.chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect::<Vec<f32>>()
    };
    let u = |b: &[u8]| {
        b.chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect::<Vec<u32>>()
    };
    let (ss, s) = get("s", safetensors::Dtype::F32)?;
    let [n, obs_dim] = ss[..] else {
        return Err(bad(format!("'s' must be [N, obs], is {ss:?}")));
    };
    if n == 0 {
        return Err(bad("the dataset holds no transition".into()));
    }
    let (sa, a) = get("a", safetensors::Dtype::F32)?;
    let (sn, s_next) = get("s_next", safetensors::Dtype::F32)?;
    let (sc, c) = get("c", safetensors::Dtype::F32)?;
    let act_dim = match sa[..] {
        [m, d] if m == n => d,
        _ => return Err(bad(format!("'a' must be [{n}, act], is {sa:?}"))),
    };
    if sn != ss {
        return Err(bad(format!("'s_next' is {sn:?}, 's' is {ss:?}")));
    }
    let cfg_dim = match sc[..] {
        [m, d] if m == n && d == header.config_names.len() => d,
        _ => {
            return Err(bad(format!(
                "'c' must be [{n}, {}] ({}), is {sc:?}",
                header.config_names.len(),
                header.config_names.join(", ")
            )))
        }
    };
    let mut t = Transitions {
        obs_dim,
        act_dim,
        cfg_dim,
        s: f(&s),
        a: f(&a),
        s_next: f(&s_next),
        c: f(&c),
        ..Default::default()
    };
    for (name, dtype) in [
        ("reward", safetensors::Dtype::F32),
        ("terminated", safetensors::Dtype::U8),
        ("truncated", safetensors::Dtype::U8),
        ("episode", safetensors::Dtype::U32),
        ("robot", safetensors::Dtype::U32),
    ] {
        let (shape, data) = get(name, dtype)?;
        if shape != [n] {
            return Err(bad(format!("'{name}' must be [{n}], is {shape:?}")));
        }
        match name {
            "reward" => t.reward = f(&data),
            "terminated" => t.terminated = data.iter().map(|&b| b != 0).collect(),
            "truncated" => t.truncated = data.iter().map(|&b| b != 0).collect(),
            "episode" => t.episode = u(&data),
            _ => t.robot = u(&data),
        }
    }
    for (name, v) in [
        ("s", &t.s),
        ("a", &t.a),
        ("s_next", &t.s_next),
        ("c", &t.c),
        ("reward", &t.reward),
    ] {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(bad(format!(
                "'{name}' holds a non-finite value ({}) at flat index {i}",
                v[i]
            )));
        }
    }
    if let Some(&r) = t.robot.iter().find(|&&r| r as usize >= header.robots.len()) {
        return Err(bad(format!(
            "robot id {r} but the header lists {} robots",
            header.robots.len()
        )));
    }
    Ok((t, header))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Transitions, DatasetHeader) {
        let mut t = Transitions::new(2, 1, 2);
        t.push(
            &[0.1, 0.2],
            &[0.5],
            &[0.2, 0.3],
            &[1.0, 1.5],
            1.0,
            false,
            false,
            0,
            0,
        );
        t.push(
            &[0.2, 0.3],
            &[-0.5],
            &[0.4, 0.1],
            &[1.0, 1.5],
            0.5,
            true,
            false,
            0,
            0,
        );
        t.push(
            &[0.0, 0.0],
            &[0.1],
            &[0.1, 0.1],
            &[2.0, 0.5],
            0.0,
            false,
            true,
            1,
            1,
        );
        let src = |c: Vec<f64>| RobotSource {
            config: c,
            policy_kind: "random".into(),
            policy: None,
            seed: 1,
        };
        let h = DatasetHeader {
            version: FORMAT_VERSION,
            family: "hopper".into(),
            obs_mode: "angle".into(),
            config_names: vec!["torso_length".into(), "thigh_length".into()],
            robots: vec![src(vec![1.0, 1.5]), src(vec![2.0, 0.5])],
            purpose: "test".into(),
            code_version: "test".into(),
        };
        (t, h)
    }

    /// The third row alone keeps its own numbers and ids; the first two keep theirs.
    #[test]
    fn select_keeps_the_chosen_rows_whole() {
        let (t, _) = sample();
        let last = t.select(|i| i == 2);
        assert_eq!(last.s, vec![0.0, 0.0]);
        assert_eq!(
            (last.a.clone(), last.s_next.clone()),
            (vec![0.1], vec![0.1, 0.1])
        );
        assert_eq!(last.c, vec![2.0, 0.5]);
        assert_eq!(
            (last.episode.clone(), last.robot.clone()),
            (vec![1], vec![1])
        );
        assert_eq!(
            (last.terminated[0], last.truncated[0], last.reward[0]),
            (false, true, 0.0)
        );
        let first = t.select(|i| t.episode[i] == 0);
        assert_eq!(first.len(), 2);
        assert_eq!(first.s, vec![0.1, 0.2, 0.2, 0.3]);
        assert_eq!(first.reward, vec![1.0, 0.5]);
        assert!(t.select(|_| false).is_empty());
    }

    #[test]
    fn round_trip_and_rejections() {
        let dir = std::env::temp_dir().join(format!("irgail-ds-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("d.safetensors");
        let (t, h) = sample();
        save(&path, &t, &h).unwrap();
        let (t2, h2) = load(&path).unwrap();
        assert_eq!((t2, h2), (t.clone(), h.clone()));
        // Truncated.
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 5]).unwrap();
        let e = load(&path).unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
        // NaN in the data.
        let mut nan = t.clone();
        nan.s[3] = f32::NAN;
        save(&path, &nan, &h).unwrap();
        assert!(load(&path)
            .unwrap_err()
            .to_string()
            .contains("'s' holds a non-finite value"));
        // A configuration of the wrong length for the header.
        let mut h3 = h.clone();
        h3.config_names.push("extra".into());
        save(&path, &t, &h3).unwrap();
        assert!(load(&path)
            .unwrap_err()
            .to_string()
            .contains("'c' must be [3, 3]"));
        // Robot ids beyond the header, and an empty dataset.
        let mut h4 = h.clone();
        h4.robots.pop();
        save(&path, &t, &h4).unwrap();
        assert!(load(&path)
            .unwrap_err()
            .to_string()
            .contains("robot id 1 but the header lists 1"));
        save(&path, &Transitions::new(2, 1, 2), &h).unwrap();
        assert!(load(&path)
            .unwrap_err()
            .to_string()
            .contains("no transition"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
