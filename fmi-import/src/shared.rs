//! What every instance of one loaded FMU shares: the loaded binary, the model description and
//! the extraction folder, kept alive by the [`Fmu`](crate::Fmu) and each of its instances.

use crate::extraction::ExtractionDir;
use crate::ffi::Api;
use crate::model_description::ModelDescription;

/// What every instance of one loaded FMU shares. Field order is drop order: the library is
/// unloaded before the extracted folder is deleted.
pub(crate) struct Shared {
    pub api: Api,
    pub model_description: ModelDescription,
    pub resource_uri: String,
    pub dir: ExtractionDir,
}
