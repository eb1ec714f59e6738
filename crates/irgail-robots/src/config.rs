//! One robot instance of a family: a validated configuration vector.
use crate::{Family, RobotError};
use serde::{Deserialize, Serialize};

/// A robot instance: factors relative to Gymnasium's model, one per [`Family::params`] entry,
/// each inside the family's configuration space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotConfig {
    family: Family,
    values: Vec<f64>,
}

impl RobotConfig {
    /// Gymnasium's robot (every factor 1.0).
    pub fn default_for(family: Family) -> Self {
        Self {
            family,
            values: vec![1.0; family.params().len()],
        }
    }

    /// A configuration from a full vector, validated against the configuration space.
    pub fn new(family: Family, values: Vec<f64>) -> Result<Self, RobotError> {
        let params = family.params();
        if values.len() != params.len() {
            return Err(RobotError::ConfigLen {
                family: family.name(),
                expected: params.len(),
                names: family.param_names(),
                got: values.len(),
            });
        }
        for (spec, &value) in params.iter().zip(&values) {
            // NaN fails both comparisons' negation, so it is rejected here too.
            if !(value >= spec.low && value <= spec.high) {
                return Err(RobotError::OutOfRange {
                    family: family.name(),
                    param: spec.name,
                    value,
                    low: spec.low,
                    high: spec.high,
                });
            }
        }
        Ok(Self { family, values })
    }

    /// Parses `name=value,name=value` (missing names stay at 1.0; an empty string is the default).
    pub fn parse(family: Family, text: &str) -> Result<Self, RobotError> {
        let params = family.params();
        let mut values = vec![1.0; params.len()];
        let mut given: Vec<Option<f64>> = vec![None; params.len()];
        let example = format!("{}=1.5", params[0].name);
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let bad = || RobotError::BadConfigItem {
                item: item.to_string(),
                example: example.clone(),
            };
            let (name, value) = item.split_once('=').ok_or_else(bad)?;
            let value: f64 = value.trim().parse().map_err(|_| bad())?;
            let index = params
                .iter()
                .position(|p| p.name == name.trim())
                .ok_or_else(|| RobotError::UnknownParam {
                    family: family.name(),
                    name: name.trim().to_string(),
                    valid: family.param_names(),
                })?;
            if let Some(first) = given[index] {
                return Err(RobotError::RepeatedParam {
                    name: params[index].name.to_string(),
                    first,
                    second: value,
                });
            }
            given[index] = Some(value);
            values[index] = value;
        }
        Self::new(family, values)
    }

    /// The family.
    pub fn family(&self) -> Family {
        self.family
    }

    /// The factors, in [`Family::params`] order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The factor called `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.family
            .params()
            .iter()
            .position(|p| p.name == name)
            .map(|i| self.values[i])
    }

    /// Coordinates normalised to the unit cube of the configuration space (0 = low, 1 = high).
    pub fn normalised(&self) -> Vec<f64> {
        self.family
            .params()
            .iter()
            .zip(&self.values)
            .map(|(p, v)| (v - p.low) / (p.high - p.low))
            .collect()
    }

    /// The configuration at normalised coordinates `u` (each in [0, 1]).
    pub fn from_normalised(family: Family, u: &[f64]) -> Result<Self, RobotError> {
        let params = family.params();
        if u.len() != params.len() {
            return Err(RobotError::ConfigLen {
                family: family.name(),
                expected: params.len(),
                names: family.param_names(),
                got: u.len(),
            });
        }
        Self::new(
            family,
            params
                .iter()
                .zip(u)
                .map(|(p, x)| p.low + x * (p.high - p.low))
                .collect(),
        )
    }
}

impl std::fmt::Display for RobotConfig {
    /// `name=value,...`, parseable by [`RobotConfig::parse`].
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let items: Vec<String> = self
            .family
            .params()
            .iter()
            .zip(&self.values)
            .map(|(p, v)| format!("{}={}", p.name, v))
            .collect();
        f.write_str(&items.join(","))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_parameter_named_twice_is_an_error() {
        let e = RobotConfig::parse(Family::InvertedPendulum, "gear=1.0,gear=1.5").unwrap_err();
        assert_eq!(
            e.to_string(),
            "parameter 'gear' is given twice (values 1 and 1.5); name each parameter once"
        );
    }

    #[test]
    fn parse_round_trips_and_defaults_to_one() {
        let c = RobotConfig::parse(Family::Hopper, "thigh_length=2.5").unwrap();
        assert_eq!(c.values(), &[1.0, 2.5]);
        assert_eq!(
            RobotConfig::parse(Family::Hopper, &c.to_string()).unwrap(),
            c
        );
        assert_eq!(
            RobotConfig::parse(Family::Swimmer, "").unwrap(),
            RobotConfig::default_for(Family::Swimmer)
        );
    }

    #[test]
    fn bad_configurations_name_the_value_and_the_valid_range() {
        let e = RobotConfig::parse(Family::Hopper, "thigh_length=3.5").unwrap_err();
        assert_eq!(
            e.to_string(),
            "hopper.thigh_length = 3.5 is outside the configuration space [0.5, 3]"
        );
        let e = RobotConfig::parse(Family::Hopper, "shin=1").unwrap_err();
        assert!(
            e.to_string().contains("no parameter 'shin'")
                && e.to_string().contains("torso_length, thigh_length")
        );
        let e = RobotConfig::parse(Family::Walker2d, "thigh_length").unwrap_err();
        assert!(matches!(e, RobotError::BadConfigItem { .. }), "{e}");
        let e = RobotConfig::new(Family::InvertedPendulum, vec![1.0, f64::NAN]).unwrap_err();
        assert!(
            matches!(e, RobotError::OutOfRange { param: "gear", .. }),
            "{e}"
        );
        let e = RobotConfig::new(Family::Swimmer, vec![1.0]).unwrap_err();
        assert!(e.to_string().contains("3 configuration parameters"), "{e}");
        assert!("ant"
            .parse::<Family>()
            .unwrap_err()
            .to_string()
            .contains("hopper"));
        assert_eq!("Hopper-v5".parse::<Family>().unwrap(), Family::Hopper);
    }

    #[test]
    fn normalised_coordinates_invert() {
        let c =
            RobotConfig::parse(Family::HalfCheetah, "torso_length=2.0,back_leg_gear=0.5").unwrap();
        let u = c.normalised();
        assert!((u[0] - 0.75).abs() < 1e-12 && u[2].abs() < 1e-12);
        let back = RobotConfig::from_normalised(Family::HalfCheetah, &u).unwrap();
        for (a, b) in back.values().iter().zip(c.values()) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
