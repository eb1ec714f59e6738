//! A representation trainer's checkpoint: its tensors (networks and optimiser moments) and the
//! JSON state beside them, and restoring both onto a trainer built on the same data.
use super::train::ReprTrainer;
use crate::adam::named_vars;
use crate::{LearnError, Result};
use candle_core::Tensor;

impl ReprTrainer {
    /// All tensors of a checkpoint: networks (`model.*`, `mine_s.*`, `mine_a.*`, and with the
    /// adversarial probes `adv_s.*`, `adv_a.*`) and the optimisers' moments (`opt.*`, `opt_ts.*`,
    /// `opt_ta.*`, `opt_adv_s.*`, `opt_adv_a.*`).
    pub fn tensors(&self) -> Result<Vec<(String, Tensor)>> {
        let mut out = Vec::new();
        for (prefix, vars) in [
            ("model", &self.model.vars),
            ("mine_s", &self.mine_s.vars),
            ("mine_a", &self.mine_a.vars),
        ] {
            for (k, v) in named_vars(vars) {
                out.push((format!("{prefix}.{k}"), v.as_tensor().clone()));
            }
        }
        for (prefix, opt) in [
            ("opt", &self.opt),
            ("opt_ts", &self.opt_ts),
            ("opt_ta", &self.opt_ta),
        ] {
            out.extend(
                opt.state()?
                    .into_iter()
                    .map(|(k, t)| (format!("{prefix}.{k}"), t)),
            );
        }
        for (prefix, adv) in self.adversaries() {
            for (k, v) in named_vars(&adv.vars) {
                out.push((format!("{prefix}.{k}"), v.as_tensor().clone()));
            }
            let state = adv.opt.state()?.into_iter();
            out.extend(state.map(|(k, t)| (format!("opt_{prefix}.{k}"), t)));
        }
        Ok(out)
    }

    /// Everything else a resumed run needs, as JSON.
    pub fn state_json(&self) -> serde_json::Value {
        let mut state = serde_json::json!({
            "cfg": self.model.cfg,
            "dims": self.model.dims,
            "norm": [self.model.norm.0, self.model.norm.1, self.model.norm.2],
            "step": self.step,
            "adam_steps": [self.opt.step, self.opt_ts.step, self.opt_ta.step],
            "mine_ma": [self.mine_s.moving_average(), self.mine_a.moving_average()],
            "adversary_adam_steps": self.adversaries().map(|(_, a)| a.opt.step).collect::<Vec<_>>(),
            "rng": self.rng,
        });
        // Only where dimensions were pruned, so that other checkpoints stay as they were.
        if let Some(active) = &self.model.active {
            state["active"] = serde_json::json!(active);
        }
        if let Some(align) = &self.model.align {
            state["align"] = serde_json::json!(align);
        }
        state
    }

    /// Restores a checkpoint written from [`ReprTrainer::tensors`] and [`ReprTrainer::state_json`]
    /// onto a trainer built on the same data and settings.
    pub fn restore(
        &mut self,
        tensors: &std::collections::HashMap<String, Tensor>,
        state: &serde_json::Value,
    ) -> Result<()> {
        let bad = |why: String| LearnError::Checkpoint {
            path: "(representation checkpoint)".into(),
            why,
        };
        for (prefix, vars) in [
            ("model", &self.model.vars),
            ("mine_s", &self.mine_s.vars),
            ("mine_a", &self.mine_a.vars),
        ] {
            crate::checkpoint::load_into(vars, &format!("{prefix}."), tensors).map_err(bad)?;
        }
        let steps: Vec<usize> = serde_json::from_value(state["adam_steps"].clone())
            .map_err(|e| bad(format!("adam_steps: {e}")))?;
        for ((prefix, opt), step) in [
            ("opt", &mut self.opt),
            ("opt_ts", &mut self.opt_ts),
            ("opt_ta", &mut self.opt_ta),
        ]
        .into_iter()
        .zip(steps)
        {
            opt.restore(step, |k| tensors.get(&format!("{prefix}.{k}")).cloned())
                .map_err(bad)?;
        }
        let adv_steps: Vec<usize> = match state.get("adversary_adam_steps") {
            Some(v) => serde_json::from_value(v.clone())
                .map_err(|e| bad(format!("adversary_adam_steps: {e}")))?,
            None => Vec::new(),
        };
        let with = self.adversaries().count();
        if adv_steps.len() != with {
            return Err(bad(format!(
                "{} adversarial probe(s) in the checkpoint, {with} in these settings",
                adv_steps.len()
            )));
        }
        for ((prefix, adv), step) in [("adv_s", &mut self.adv_s), ("adv_a", &mut self.adv_a)]
            .into_iter()
            .filter_map(|(p, a)| a.as_mut().map(|a| (p, a)))
            .zip(adv_steps)
        {
            crate::checkpoint::load_into(&adv.vars, &format!("{prefix}."), tensors).map_err(bad)?;
            adv.opt
                .restore(step, |k| tensors.get(&format!("opt_{prefix}.{k}")).cloned())
                .map_err(bad)?;
        }
        let ma: Vec<Option<f64>> = serde_json::from_value(state["mine_ma"].clone())
            .map_err(|e| bad(format!("mine_ma: {e}")))?;
        self.mine_s
            .set_moving_average(ma.first().copied().flatten());
        self.mine_a.set_moving_average(ma.get(1).copied().flatten());
        self.rng =
            serde_json::from_value(state["rng"].clone()).map_err(|e| bad(format!("rng: {e}")))?;
        self.step = state["step"]
            .as_u64()
            .ok_or_else(|| bad("no step".into()))? as usize;
        Ok(())
    }
}

impl ReprTrainer {
    /// The adversarial probes that exist, with their checkpoint prefixes.
    fn adversaries(&self) -> impl Iterator<Item = (&'static str, &super::adversary::Adversary)> {
        [("adv_s", &self.adv_s), ("adv_a", &self.adv_a)]
            .into_iter()
            .filter_map(|(p, a)| a.as_ref().map(|a| (p, a)))
    }
}
