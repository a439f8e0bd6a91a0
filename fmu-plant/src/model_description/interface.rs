//! The GUID and what every generator of the model description shares: the binary described
//! ([`Build`]), the [`Interface`] computed once, the number format and the errors.

use std::fmt::Write as _;

use sha2::{Digest, Sha256};

use plant_model::Plant;

use super::structure::{structure, Structure};
use crate::variables::{self, FmuVariable};

/// `modelIdentifier`: the shared library is `binaries/linux64/ies.so`.
pub const MODEL_IDENTIFIER: &str = "ies";

/// Errors while writing the model description.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    /// A unit without a known SI decomposition.
    #[error(
        "unit {unit:?} of {variable} has no UnitDefinition; add it to model_description::base_unit"
    )]
    UnknownUnit {
        /// The unit.
        unit: String,
        /// A variable using it.
        variable: String,
    },
    /// The plant could not be evaluated.
    #[error(transparent)]
    Model(#[from] plant_model::ModelError),
    /// Writing failed.
    #[error("writing the XML failed: {0}")]
    Io(#[from] std::io::Error),
}

/// Formats a real for the XML: shortest round-trip text.
#[must_use]
pub fn real(v: f64) -> String {
    if v == 0.0 {
        "0".to_owned()
    } else if (1e-4..1e16).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Which binary a model description describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Build {
    /// `ies.fmu`.
    Production,
    /// `ies-fault-injection.fmu`, the cargo feature `fault-injection` (see [`crate::fault`]):
    /// its own GUID, so that neither binary accepts the other's description.
    FaultInjection,
}

impl Build {
    /// The build this code was compiled as.
    pub const CURRENT: Self = if cfg!(feature = "fault-injection") {
        Self::FaultInjection
    } else {
        Self::Production
    };

    /// File stem of the packed FMU.
    #[must_use]
    pub const fn fmu_stem(self) -> &'static str {
        match self {
            Self::Production => "ies",
            Self::FaultInjection => "ies-fault-injection",
        }
    }
}

/// The GUID of the interface described by `table`, for the build this code was compiled as.
#[must_use]
pub fn guid(table: &[FmuVariable]) -> String {
    guid_for(table, Build::CURRENT)
}

/// The GUID of the interface described by `table` in `build`.
#[must_use]
pub fn guid_for(table: &[FmuVariable], build: Build) -> String {
    let mut text = format!("ies FMI 2.0 interface v1; modelIdentifier {MODEL_IDENTIFIER}\n");
    if build == Build::FaultInjection {
        text.push_str("fault-injection test build\n");
    }
    for v in table {
        let _ = writeln!(
            text,
            "{}|{}|{:?}|{:?}|{:?}|{:?}|{:?}|{}|{:e}|{:e}|{:?}|{:?}",
            v.name,
            v.vr,
            v.role,
            v.causality,
            v.variability,
            v.initial,
            v.unit,
            v.description,
            v.min,
            v.max,
            v.range_policy,
            v.start
        );
    }
    let digest = Sha256::digest(text.as_bytes());
    let mut b = [0u8; 16];
    b.copy_from_slice(&digest[..16]);
    // RFC 9562 layout: version 8 (custom, hash-based), variant 10.
    b[6] = (b[6] & 0x0f) | 0x80;
    b[8] = (b[8] & 0x3f) | 0x80;
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// Everything the generator needs, computed once.
#[derive(Debug, Clone)]
pub struct Interface {
    /// The binary described.
    pub build: Build,
    /// The variable table.
    pub table: Vec<FmuVariable>,
    /// The GUID.
    pub guid: String,
    /// Dependency structure.
    pub structure: Structure,
}

impl Interface {
    /// The interface of the default (calibrated) plant at its nominal equilibrium.
    pub fn default_plant() -> Result<Self, DescriptionError> {
        Self::for_build(Build::Production)
    }

    /// [`Self::default_plant`] for the binary `build`.
    pub fn for_build(build: Build) -> Result<Self, DescriptionError> {
        let plant = Plant::default();
        let op = plant.nominal()?;
        let table = variables::table(&op, &plant.params);
        let guid = guid_for(&table, build);
        let structure = structure(&plant, &op, &table);
        Ok(Self {
            build,
            table,
            guid,
            structure,
        })
    }
}
