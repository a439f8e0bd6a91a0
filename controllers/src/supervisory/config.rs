//! Subsystem configurations of the lower layer: which plant states and inputs each decentralized
//! tracking MPC owns (paper section 5.1, configurations (a), (b), (c)).
//!
//! Configurations are data: (a) is built from the plant's decomposition ([`from_decomposition`]),
//! (b) and (c) are read from `controller/configs/supervisory.toml` ([`CONFIG_TOML`]) by the names
//! of [`plant_model::variables`]. Every configuration covers each state and each continuous input
//! exactly once ([`Configuration::new`] checks).

use std::collections::BTreeMap;

use plant_model::variables::{input_index, state_index, INPUTS, STATES};
use plant_model::{NU, NX};
use serde::Deserialize;

use crate::shared::plant_indices;
use decomposition::{Decomposition, NodeKind};

/// The configuration file of P3 and P4, compiled in.
pub const CONFIG_TOML: &str = include_str!("../../configs/supervisory.toml");

/// Lower-layer horizon of the slow subsystem of configuration (a), at 5 s sampling: the longest
/// of the fast EMPCs' horizons (the paper's "10 or 12"), so that the storage and building
/// states see a full minute of their references.
pub const SLOW_HORIZON: usize = 12;

/// Horizons of the fast EMPCs of Table 4 (fast subsystems 1, 2, 3), followed by the lower MPCs
/// of configuration (a) on the same subsystems.
pub const FAST_HORIZONS: [usize; 3] = [10, 12, 10];

/// What is wrong with a configuration.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ConfigError {
    /// The file is not valid TOML or does not have the expected shape.
    #[error("configuration file: {0}")]
    Parse(String),
    /// The file has no configuration of this name.
    #[error("configuration {0:?} not in the file")]
    Missing(String),
    /// A name that is not a state (or an input) of the plant.
    #[error("{config}/{subsystem}: {kind} {name:?} is not a plant {kind}")]
    UnknownName {
        /// Configuration.
        config: String,
        /// Subsystem.
        subsystem: String,
        /// `"state"` or `"input"`.
        kind: &'static str,
        /// The offending name.
        name: String,
    },
    /// A variable in two subsystems (or twice in one).
    #[error("{config}: {kind} {name} is in both {first:?} and {second:?}")]
    Overlap {
        /// Configuration.
        config: String,
        /// `"state"` or `"input"`.
        kind: &'static str,
        /// Variable name.
        name: &'static str,
        /// First subsystem holding it.
        first: String,
        /// Second subsystem holding it.
        second: String,
    },
    /// Variables in no subsystem.
    #[error("{config}: {kind}s in no subsystem: {names:?}")]
    Uncovered {
        /// Configuration.
        config: String,
        /// `"state"` or `"input"`.
        kind: &'static str,
        /// Their names.
        names: Vec<&'static str>,
    },
    /// A subsystem without inputs (it could not act) or without states, or with horizon 0.
    #[error("{config}/{subsystem}: {why}")]
    Invalid {
        /// Configuration.
        config: String,
        /// Subsystem.
        subsystem: String,
        /// What is wrong.
        why: String,
    },
}

/// One lower-layer subsystem: plant indices (0-based) of its states and inputs, and its horizon.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SubsystemSpec {
    /// Name used in reports (`track_err <name>`).
    pub name: String,
    /// Plant state indices, ascending.
    pub states: Vec<usize>,
    /// Plant input indices, ascending.
    pub inputs: Vec<usize>,
    /// Horizon N of the tracking MPC (5 s samples).
    pub horizon: usize,
}

/// A checked partition of the plant's states and inputs into lower-layer subsystems.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Configuration {
    /// Name (`P2`, `P3`, `P4`).
    pub name: String,
    /// The subsystems.
    pub subsystems: Vec<SubsystemSpec>,
}

impl Configuration {
    /// Checks that every state and input is in exactly one subsystem and that each subsystem
    /// has states, inputs and a positive horizon.
    pub fn new(name: &str, mut subsystems: Vec<SubsystemSpec>) -> Result<Self, ConfigError> {
        let mut state_owner: [Option<usize>; NX] = [None; NX];
        let mut input_owner: [Option<usize>; NU] = [None; NU];
        let names: Vec<String> = subsystems.iter().map(|s| s.name.clone()).collect();
        for (j, s) in subsystems.iter_mut().enumerate() {
            let invalid = |why: &str| ConfigError::Invalid {
                config: name.into(),
                subsystem: s.name.clone(),
                why: why.into(),
            };
            if s.states.is_empty() {
                return Err(invalid("no states"));
            }
            if s.inputs.is_empty() {
                return Err(invalid(
                    "no inputs: a tracking MPC needs something to act on",
                ));
            }
            if s.horizon == 0 {
                return Err(invalid("horizon must be at least 1"));
            }
            for (kind, list, owners) in [
                ("state", &s.states, &mut state_owner[..]),
                ("input", &s.inputs, &mut input_owner[..]),
            ] {
                for &i in list {
                    if let Some(first) = owners[i] {
                        return Err(ConfigError::Overlap {
                            config: name.into(),
                            kind,
                            name: if kind == "state" {
                                STATES[i].name
                            } else {
                                INPUTS[i].name
                            },
                            first: names[first].clone(),
                            second: s.name.clone(),
                        });
                    }
                    owners[i] = Some(j);
                }
            }
            s.states.sort_unstable();
            s.inputs.sort_unstable();
        }
        for (kind, owners, names) in [
            (
                "state",
                &state_owner[..],
                STATES.iter().map(|v| v.name).collect::<Vec<_>>(),
            ),
            (
                "input",
                &input_owner[..],
                INPUTS.iter().map(|v| v.name).collect::<Vec<_>>(),
            ),
        ] {
            let missing: Vec<&'static str> = owners
                .iter()
                .zip(names)
                .filter(|(o, _)| o.is_none())
                .map(|(_, n)| n)
                .collect();
            if !missing.is_empty() {
                return Err(ConfigError::Uncovered {
                    config: name.into(),
                    kind,
                    names: missing,
                });
            }
        }
        Ok(Self {
            name: name.into(),
            subsystems,
        })
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSubsystem {
    name: String,
    states: Vec<String>,
    inputs: Vec<String>,
    horizon: usize,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConfiguration {
    subsystems: Vec<RawSubsystem>,
}

/// Reads configuration `name` from a TOML text of the shape of [`CONFIG_TOML`].
pub fn from_toml(text: &str, name: &str) -> Result<Configuration, ConfigError> {
    let file: BTreeMap<String, RawConfiguration> =
        toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
    let raw = file
        .get(name)
        .ok_or_else(|| ConfigError::Missing(name.into()))?;
    let mut subsystems = Vec::with_capacity(raw.subsystems.len());
    for s in &raw.subsystems {
        let resolve = |kind: &'static str, names: &[String]| -> Result<Vec<usize>, ConfigError> {
            names
                .iter()
                .map(|n| {
                    let index = if kind == "state" {
                        state_index(n)
                    } else {
                        input_index(n)
                    };
                    index.ok_or_else(|| ConfigError::UnknownName {
                        config: name.into(),
                        subsystem: s.name.clone(),
                        kind,
                        name: n.clone(),
                    })
                })
                .collect()
        };
        subsystems.push(SubsystemSpec {
            name: s.name.clone(),
            states: resolve("state", &s.states)?,
            inputs: resolve("input", &s.inputs)?,
            horizon: s.horizon,
        });
    }
    Configuration::new(name, subsystems)
}

/// Configuration (a): the slow subsystem and the fast subsystems of the decomposition, with
/// the fast EMPCs' horizons ([`FAST_HORIZONS`], then 10 for any further fast subsystem) and
/// [`SLOW_HORIZON`] for the slow one.
pub fn from_decomposition(name: &str, d: &Decomposition) -> Result<Configuration, ConfigError> {
    let subsystems = d
        .subsystems
        .iter()
        .enumerate()
        .map(|(j, s)| SubsystemSpec {
            name: s.name.clone(),
            states: plant_indices(d, &s.states, NodeKind::State),
            inputs: plant_indices(d, &s.inputs, NodeKind::Input),
            horizon: if j == 0 {
                SLOW_HORIZON
            } else {
                FAST_HORIZONS.get(j - 1).copied().unwrap_or(10)
            },
        })
        .collect();
    Configuration::new(name, subsystems)
}
