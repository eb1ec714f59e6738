//! Checkpoints: a `safetensors` file of named tensors (readable from PyTorch/NumPy with the
//! `safetensors` package) plus a JSON metadata file, both written atomically (temp file + rename).
//!
//! `<stem>.safetensors` is written first and `<stem>.json` last; the JSON records the weights
//! file's size, so a truncated or mismatched pair is rejected when loading.
use crate::{LearnError, Result};
use candle_core::{Device, Tensor};
use candle_nn::VarMap;
use irgail_core::dataset::Raw;
use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn io(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> LearnError {
    let context = context.into();
    move |source| LearnError::Io { context, source }
}

/// Writes `bytes` to `path` through a temp file in the same directory and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    std::fs::write(&tmp, bytes).map_err(io(format!("cannot write {}", tmp.display())))?;
    std::fs::File::open(&tmp)
        .and_then(|f| f.sync_all())
        .map_err(io(format!("cannot sync {}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(io(format!(
        "cannot rename {} to {}",
        tmp.display(),
        path.display()
    )))
}

/// The two files of checkpoint `stem` in `dir`.
pub fn paths(dir: &Path, stem: &str) -> (PathBuf, PathBuf) {
    (
        dir.join(format!("{stem}.safetensors")),
        dir.join(format!("{stem}.json")),
    )
}

/// Saves `tensors` and `meta` (a JSON object; `weights_bytes` is added) as checkpoint `stem`.
pub fn save(dir: &Path, stem: &str, tensors: &[(String, Tensor)], mut meta: Value) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io(format!("cannot create {}", dir.display())))?;
    let (wpath, mpath) = paths(dir, stem);
    let views = tensors
        .iter()
        .map(|(k, t)| {
            let v = t
                .to_dtype(candle_core::DType::F32)?
                .flatten_all()?
                .to_vec1::<f32>()?;
            Ok((k.clone(), Raw::f32(&v, t.dims().to_vec())))
        })
        .collect::<Result<Vec<_>>>()?;
    let bytes = safetensors::tensor::serialize(views.iter().map(|(k, r)| (k.clone(), r)), None)
        .map_err(|e| LearnError::Checkpoint {
            path: wpath.display().to_string(),
            why: e.to_string(),
        })?;
    write_atomic(&wpath, &bytes)?;
    meta["weights_bytes"] = Value::from(bytes.len());
    let text = serde_json::to_string_pretty(&meta).expect("JSON serialises");
    write_atomic(&mpath, text.as_bytes())
}

/// Loads checkpoint `stem` from `dir`: its tensors and its metadata.
pub fn load(dir: &Path, stem: &str, device: &Device) -> Result<(HashMap<String, Tensor>, Value)> {
    let (wpath, mpath) = paths(dir, stem);
    let bad = |p: &Path, why: String| LearnError::Checkpoint {
        path: p.display().to_string(),
        why,
    };
    let text =
        std::fs::read_to_string(&mpath).map_err(|e| bad(&mpath, format!("cannot read: {e}")))?;
    let meta: Value = serde_json::from_str(&text)
        .map_err(|e| bad(&mpath, format!("not valid JSON (truncated?): {e}")))?;
    let bytes = std::fs::read(&wpath).map_err(|e| bad(&wpath, format!("cannot read: {e}")))?;
    if let Some(want) = meta.get("weights_bytes").and_then(Value::as_u64) {
        if want != bytes.len() as u64 {
            return Err(bad(
                &wpath,
                format!(
                    "has {} bytes, its metadata says {want} (truncated or from another checkpoint)",
                    bytes.len()
                ),
            ));
        }
    }
    let tensors = candle_core::safetensors::load_buffer(&bytes, device)
        .map_err(|e| bad(&wpath, format!("not a valid safetensors file: {e}")))?;
    Ok((tensors, meta))
}

/// The saved tensor `key` of `tensors`, checked to have shape `dims`; the error names the key
/// and both shapes.
pub fn shaped<'t>(
    tensors: &'t HashMap<String, Tensor>,
    key: &str,
    dims: &[usize],
) -> std::result::Result<&'t Tensor, String> {
    let t = tensors
        .get(key)
        .ok_or_else(|| format!("missing tensor '{key}'"))?;
    if t.dims() != dims {
        return Err(format!(
            "tensor '{key}' has shape {:?}, expected {dims:?}",
            t.dims()
        ));
    }
    Ok(t)
}

/// Sets every variable `name` of `vars` to the saved tensor `prefix` + `name` (as f32), each
/// checked by [`shaped`]. The one loader of saved weights: policies, representations and
/// discriminators.
pub fn load_into(
    vars: &VarMap,
    prefix: &str,
    tensors: &HashMap<String, Tensor>,
) -> std::result::Result<(), String> {
    for (name, var) in vars.data().lock().expect("var map lock").iter() {
        let t = shaped(tensors, &format!("{prefix}{name}"), var.as_tensor().dims())?;
        t.to_dtype(candle_core::DType::F32)
            .and_then(|t| var.set(&t))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_into_sets_each_variable_and_names_a_missing_or_misshapen_tensor() {
        let vars = VarMap::new();
        let vb = candle_nn::VarBuilder::from_varmap(&vars, candle_core::DType::F32, &Device::Cpu);
        vb.get_with_hints((2, 3), "w", candle_nn::Init::Const(0.0))
            .unwrap();
        let saved = |shape: (usize, usize)| {
            let n = shape.0 * shape.1;
            let v: Vec<f32> = (0..n).map(|i| i as f32 * 0.5).collect();
            HashMap::from([(
                "net.w".to_string(),
                Tensor::from_vec(v, shape, &Device::Cpu).unwrap(),
            )])
        };
        load_into(&vars, "net.", &saved((2, 3))).unwrap();
        let w = vars.data().lock().unwrap()["w"].as_tensor().clone();
        assert_eq!(
            w.to_vec2::<f32>().unwrap(),
            [[0.0, 0.5, 1.0], [1.5, 2.0, 2.5]]
        );
        assert_eq!(
            load_into(&vars, "net.", &saved((3, 2))).unwrap_err(),
            "tensor 'net.w' has shape [3, 2], expected [2, 3]"
        );
        assert_eq!(
            load_into(&vars, "other.", &saved((2, 3))).unwrap_err(),
            "missing tensor 'other.w'"
        );
    }

    #[test]
    fn round_trip_and_truncation() {
        let dir = std::env::temp_dir().join(format!("irgail-ckpt-{}", std::process::id()));
        let t = Tensor::new(&[[1.0f32, 2.0], [3.0, 4.0]], &Device::Cpu).unwrap();
        save(
            &dir,
            "c",
            &[("w".into(), t)],
            serde_json::json!({"robot": "hopper"}),
        )
        .unwrap();
        let (m, meta) = load(&dir, "c", &Device::Cpu).unwrap();
        assert_eq!(
            m["w"].to_vec2::<f32>().unwrap(),
            vec![vec![1.0, 2.0], vec![3.0, 4.0]]
        );
        assert_eq!(meta["robot"], "hopper");
        // Truncate the weights: rejected with a message that names the file and the sizes.
        let (w, _) = paths(&dir, "c");
        let bytes = std::fs::read(&w).unwrap();
        std::fs::write(&w, &bytes[..bytes.len() - 3]).unwrap();
        let e = load(&dir, "c", &Device::Cpu).unwrap_err().to_string();
        assert!(
            e.contains("c.safetensors") && e.contains("truncated"),
            "{e}"
        );
        // A missing checkpoint.
        let e = load(&dir, "nope", &Device::Cpu).unwrap_err().to_string();
        assert!(e.contains("nope.json") && e.contains("cannot read"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
