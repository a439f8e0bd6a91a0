//! `modelDescription.xml` (FMI 2.0.5 §2.2) and `documentation/index.html`, generated from the
//! variable table of [`crate::variables`], and the GUID.
//!
//! * The GUID is a hash (SHA-256, formatted as a UUID) of the canonical text of the variable
//!   table: names, value references, causalities, variabilities, units, bounds, descriptions and
//!   start values. The binary computes the same hash at `fmi2Instantiate`, so the GUID compiled
//!   into the binary and the one in the XML agree by construction, and regenerating the XML from
//!   unchanged sources gives the same bytes.
//! * `ModelStructure` dependencies come from the model itself: for states, continuous inputs and
//!   disturbances the exact forward-mode AD Jacobian (one `Dual64` evaluation per known) at three
//!   points, the nominal equilibrium plus a storage-discharging and a storage-charging point with
//!   every zero-nominal state and input moved off zero, so that dependencies that vanish only at
//!   the nominal point (spec section 6.2) are kept; an entry is a dependency if its partial is not
//!   exactly zero at any of the points. For the integer inputs z and (in `InitialUnknowns`) the
//!   parameters, which cannot be differentiated, a dependency is any change of the value when z
//!   is flipped or the parameter is scaled by 1.001 at those points.
//!
//! One job per file: `interface.rs` the GUID and the [`Interface`] the generators share,
//! `structure.rs` the dependency structure, `xml.rs` the XML and its unit definitions,
//! `documentation.rs` the HTML page; this one names them.

mod documentation;
mod interface;
mod structure;
mod xml;

pub use documentation::documentation_html;
pub use interface::{guid, guid_for, real, Build, DescriptionError, Interface, MODEL_IDENTIFIER};
pub use structure::{sample_points, structure, Structure};
pub use xml::{base_unit, model_description_xml, BaseUnit};
