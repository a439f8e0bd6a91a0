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

use std::collections::BTreeSet;
use std::fmt::Write as _;

use num_dual::Dual64;
use plant_model::{OperatingPoint, Params, Plant, NQ, NU, NW, NX, NY, NZ};
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};
use quick_xml::Writer;
use sha2::{Digest, Sha256};

use crate::instance::DEFAULT_RTOL;
use crate::logger::CATEGORIES;
use crate::variables::{
    self, Causality, FmuVariable, Initial, RangePolicy, Role, Start, PARAMETERS,
};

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

/// SI decomposition of a unit: `(kg, m, s, A, K, mol, rad, factor, offset)`.
type BaseUnit = ([i32; 7], f64, f64);

/// The `BaseUnit` of each unit symbol used by the FMU.
#[must_use]
pub fn base_unit(unit: &str) -> Option<BaseUnit> {
    //           kg  m   s   A   K  mol rad
    let b = |e: [i32; 7], factor: f64| Some((e, factor, 0.0));
    match unit {
        "A" => b([0, 0, 0, 1, 0, 0, 0], 1.0),
        "A/s" => b([0, 0, -1, 1, 0, 0, 0], 1.0),
        "A.h" => b([0, 0, 1, 1, 0, 0, 0], 3600.0),
        "mol/s" => b([0, 0, -1, 0, 0, 1, 0], 1.0),
        "mol/s2" => b([0, 0, -2, 0, 0, 1, 0], 1.0),
        "atm" => b([1, -1, -2, 0, 0, 0, 0], 101_325.0),
        "atm/s" => b([1, -1, -3, 0, 0, 0, 0], 101_325.0),
        "kW" => b([1, 2, -3, 0, 0, 0, 0], 1000.0),
        "kW/s" => b([1, 2, -4, 0, 0, 0, 0], 1000.0),
        "kW/K" => b([1, 2, -3, 0, -1, 0, 0], 1000.0),
        "kJ" => b([1, 2, -2, 0, 0, 0, 0], 1000.0),
        "kJ/K" => b([1, 2, -2, 0, -1, 0, 0], 1000.0),
        "kJ/kg" => b([0, 2, -2, 0, 0, 0, 0], 1000.0),
        "K" => b([0, 0, 0, 0, 1, 0, 0], 1.0),
        "K/s" => b([0, 0, -1, 0, 1, 0, 0], 1.0),
        "degC" => Some(([0, 0, 0, 0, 1, 0, 0], 1.0, 273.15)),
        "V" => b([1, 2, -3, -1, 0, 0, 0], 1.0),
        "V/s" => b([1, 2, -4, -1, 0, 0, 0], 1.0),
        "Ohm" => b([1, 2, -3, -2, 0, 0, 0], 1.0),
        "kg" => b([1, 0, 0, 0, 0, 0, 0], 1.0),
        "kg/s" => b([1, 0, -1, 0, 0, 0, 0], 1.0),
        "m" => b([0, 1, 0, 0, 0, 0, 0], 1.0),
        "m3" => b([0, 3, 0, 0, 0, 0, 0], 1.0),
        "s" => b([0, 0, 1, 0, 0, 0, 0], 1.0),
        "1/s" => b([0, 0, -1, 0, 0, 0, 0], 1.0),
        "W/m2" => b([1, 0, -3, 0, 0, 0, 0], 1.0),
        "rpm" => b([0, 0, -1, 0, 0, 0, 1], std::f64::consts::PI / 30.0),
        _ => None,
    }
}

/// Dependency sets of every unknown, as 0-based positions of knowns in the table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Structure {
    /// For dx\[i\]: positions of the states and inputs it depends on.
    pub derivatives: Vec<BTreeSet<usize>>,
    /// For y1 = P_sl.
    pub p_sl: BTreeSet<usize>,
    /// For each unit quantity.
    pub quantities: Vec<BTreeSet<usize>>,
    /// Extra dependencies on parameters for the initial unknowns: dx\[i\] ...
    pub derivative_params: Vec<BTreeSet<usize>>,
    /// ... P_sl ...
    pub p_sl_params: BTreeSet<usize>,
    /// ... and the quantities.
    pub quantity_params: Vec<BTreeSet<usize>>,
}

/// The three points at which the dependency structure is sampled.
#[must_use]
pub fn sample_points(op: &OperatingPoint) -> Vec<OperatingPoint> {
    let mut points = vec![op.clone()];
    for z_st in [1, 0] {
        let mut p = op.clone();
        // MT/AB increments, battery RC voltage and current off zero.
        for i in 5..9 {
            p.x[i] = 0.5;
        }
        p.x[15] = 0.01;
        p.x[17] = 20.0;
        // Storage flowing (G_stu), battery power reference nonzero.
        p.u[5] = 0.5;
        p.u[6] = 10.0;
        p.z[3] = z_st;
        points.push(p);
    }
    points
}

/// All values an unknown can take: dx, y, quantities, flattened.
fn flat(plant: &Plant, p: &OperatingPoint) -> Vec<f64> {
    let ev = plant.evaluate(&p.x, &p.u, &p.z, &p.w);
    ev.dx
        .iter()
        .chain(&ev.y)
        .chain(&ev.q.values())
        .copied()
        .collect()
}

/// Computes the dependency structure of `plant` (see the module docs).
#[must_use]
pub fn structure(plant: &Plant, op: &OperatingPoint, table: &[FmuVariable]) -> Structure {
    let n_out = NX + NY + NQ;
    let mut deps: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n_out];
    let mut param_deps: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n_out];
    let pos = |role: Role| table.iter().position(|v| v.role == role);
    let points = sample_points(op);
    for p in &points {
        // Differentiable knowns: one Dual64 evaluation per known.
        for j in 0..NX + NU + NW {
            let mut x: [Dual64; NX] = std::array::from_fn(|i| Dual64::from_re(p.x[i]));
            let mut u: [Dual64; NU] = std::array::from_fn(|i| Dual64::from_re(p.u[i]));
            let mut w: [Dual64; NW] = std::array::from_fn(|i| Dual64::from_re(p.w[i]));
            let role = if j < NX {
                x[j].eps = 1.0;
                Role::State(j)
            } else if j < NX + NU {
                u[j - NX].eps = 1.0;
                Role::Input(j - NX)
            } else {
                w[j - NX - NU].eps = 1.0;
                Role::Disturbance(j - NX - NU)
            };
            let ev = plant.evaluate(&x, &u, &p.z, &w);
            let partials = ev
                .dx
                .iter()
                .chain(&ev.y)
                .chain(&ev.q.values())
                .map(|d| d.eps)
                .collect::<Vec<_>>();
            if let Some(k) = pos(role) {
                for (o, d) in partials.iter().enumerate() {
                    if *d != 0.0 {
                        deps[o].insert(k);
                    }
                }
            }
        }
        // Integer inputs: flip each z.
        let base = flat(plant, p);
        for i in 0..NZ {
            let mut q = p.clone();
            q.z[i] = 1 - q.z[i];
            let flipped = flat(plant, &q);
            if let Some(k) = pos(Role::IntegerInput(i)) {
                for (o, (a, b)) in base.iter().zip(&flipped).enumerate() {
                    if a.to_bits() != b.to_bits() {
                        deps[o].insert(k);
                    }
                }
            }
        }
        // Parameters: scale each by 1.001.
        for (i, spec) in PARAMETERS.iter().enumerate() {
            let mut params: Params = plant.params.clone();
            (spec.set)(&mut params, (spec.get)(&plant.params) * 1.001);
            let perturbed = flat(&Plant::new(params), p);
            if let Some(k) = pos(Role::Parameter(i)) {
                for (o, (a, b)) in base.iter().zip(&perturbed).enumerate() {
                    if a.to_bits() != b.to_bits() {
                        param_deps[o].insert(k);
                    }
                }
            }
        }
    }
    Structure {
        derivatives: deps[..NX].to_vec(),
        p_sl: deps[NX].clone(),
        quantities: deps[NX + NY..].to_vec(),
        derivative_params: param_deps[..NX].to_vec(),
        p_sl_params: param_deps[NX].clone(),
        quantity_params: param_deps[NX + NY..].to_vec(),
    }
}

fn index_list(set: &BTreeSet<usize>) -> String {
    set.iter()
        .map(|k| (k + 1).to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

fn unknown(
    w: &mut Writer<Vec<u8>>,
    index: usize,
    deps: Option<&BTreeSet<usize>>,
) -> std::io::Result<()> {
    let mut e = BytesStart::new("Unknown");
    e.push_attribute(("index", (index + 1).to_string().as_str()));
    if let Some(d) = deps {
        e.push_attribute(("dependencies", index_list(d).as_str()));
    }
    w.write_event(Event::Empty(e))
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

/// Writes `modelDescription.xml`.
pub fn model_description_xml(iface: &Interface) -> Result<String, DescriptionError> {
    let table = &iface.table;
    let mut units: BTreeSet<&str> = BTreeSet::new();
    for v in table {
        if let Some(u) = v.unit {
            if base_unit(u).is_none() {
                return Err(DescriptionError::UnknownUnit {
                    unit: u.to_owned(),
                    variable: v.name.clone(),
                });
            }
            units.insert(u);
        }
    }
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let mut root = BytesStart::new("fmiModelDescription");
    root.push_attribute(("fmiVersion", "2.0"));
    root.push_attribute(("modelName", "ies"));
    root.push_attribute(("guid", iface.guid.as_str()));
    let description = "Grid-connected integrated energy system plant (PV, SOFC, microturbine + absorption chiller, electric chiller, battery, cold water storage, building): 23 states, after Wu, Yin, Pan, Liu (distributed economic MPC of integrated energy systems)";
    let description = match iface.build {
        Build::Production => description.to_owned(),
        Build::FaultInjection => format!(
            "TEST BUILD WITH FAULT INJECTION (environment variable {}, see documentation/index.html); not for studies. {description}",
            crate::fault::ENV
        ),
    };
    root.push_attribute(("description", description.as_str()));
    root.push_attribute((
        "generationTool",
        concat!("ies xtask fmu (fmu-plant ", env!("CARGO_PKG_VERSION"), ")"),
    ));
    root.push_attribute(("version", env!("CARGO_PKG_VERSION")));
    root.push_attribute(("variableNamingConvention", "flat"));
    root.push_attribute(("numberOfEventIndicators", "0"));
    w.write_event(Event::Start(root))?;

    let common = [
        ("modelIdentifier", MODEL_IDENTIFIER),
        ("needsExecutionTool", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canNotUseMemoryManagementFunctions", "true"),
        ("canGetAndSetFMUstate", "true"),
        ("canSerializeFMUstate", "true"),
        ("providesDirectionalDerivative", "true"),
    ];
    let mut me = BytesStart::new("ModelExchange");
    me.extend_attributes(common);
    me.push_attribute(("completedIntegratorStepNotNeeded", "true"));
    w.write_event(Event::Empty(me))?;
    let mut cs = BytesStart::new("CoSimulation");
    cs.extend_attributes(common);
    cs.extend_attributes([
        ("canHandleVariableCommunicationStepSize", "true"),
        ("canInterpolateInputs", "false"),
        ("maxOutputDerivativeOrder", "0"),
        ("canRunAsynchronuously", "false"),
    ]);
    w.write_event(Event::Empty(cs))?;

    w.write_event(Event::Start(BytesStart::new("UnitDefinitions")))?;
    for u in &units {
        let Some((exps, factor, offset)) = base_unit(u) else {
            continue;
        };
        let mut e = BytesStart::new("Unit");
        e.push_attribute(("name", *u));
        w.write_event(Event::Start(e))?;
        let mut b = BytesStart::new("BaseUnit");
        for (name, exp) in ["kg", "m", "s", "A", "K", "mol", "rad"].iter().zip(exps) {
            if exp != 0 {
                b.push_attribute((*name, exp.to_string().as_str()));
            }
        }
        if factor != 1.0 {
            b.push_attribute(("factor", real(factor).as_str()));
        }
        if offset != 0.0 {
            b.push_attribute(("offset", real(offset).as_str()));
        }
        w.write_event(Event::Empty(b))?;
        w.write_event(Event::End(BytesEnd::new("Unit")))?;
    }
    w.write_event(Event::End(BytesEnd::new("UnitDefinitions")))?;

    w.write_event(Event::Start(BytesStart::new("LogCategories")))?;
    for (name, description) in CATEGORIES {
        let mut e = BytesStart::new("Category");
        e.push_attribute(("name", name));
        e.push_attribute(("description", description));
        w.write_event(Event::Empty(e))?;
    }
    w.write_event(Event::End(BytesEnd::new("LogCategories")))?;

    let mut de = BytesStart::new("DefaultExperiment");
    de.extend_attributes([
        ("startTime", "0"),
        ("stopTime", "86400"),
        ("tolerance", real(DEFAULT_RTOL).as_str()),
        ("stepSize", "5"),
    ]);
    w.write_event(Event::Empty(de))?;

    w.write_event(Event::Start(BytesStart::new("ModelVariables")))?;
    for (index, v) in table.iter().enumerate() {
        w.write_event(Event::Comment(BytesText::new(&format!(
            " index {} ",
            index + 1
        ))))?;
        let mut sv = BytesStart::new("ScalarVariable");
        sv.push_attribute(("name", v.name.as_str()));
        sv.push_attribute(("valueReference", v.vr.to_string().as_str()));
        sv.push_attribute(("description", v.description.as_str()));
        sv.push_attribute(("causality", v.causality.as_str()));
        sv.push_attribute(("variability", v.variability.as_str()));
        if let Some(i) = v.initial {
            sv.push_attribute(("initial", i.as_str()));
        }
        w.write_event(Event::Start(sv))?;
        let mut t = BytesStart::new(if v.is_integer() { "Integer" } else { "Real" });
        if let Some(u) = v.unit {
            t.push_attribute(("unit", u));
        }
        if v.min.is_finite() {
            t.push_attribute((
                "min",
                if v.is_integer() {
                    format!("{}", v.min as i64)
                } else {
                    real(v.min)
                }
                .as_str(),
            ));
        }
        if v.max.is_finite() {
            t.push_attribute((
                "max",
                if v.is_integer() {
                    format!("{}", v.max as i64)
                } else {
                    real(v.max)
                }
                .as_str(),
            ));
        }
        match v.start {
            Some(Start::Real(s)) => t.push_attribute(("start", real(s).as_str())),
            Some(Start::Integer(s)) => t.push_attribute(("start", s.to_string().as_str())),
            None => {}
        }
        if let Role::Derivative(i) = v.role {
            if let Some(k) = variables::state_position(table, i) {
                t.push_attribute(("derivative", (k + 1).to_string().as_str()));
            }
        }
        w.write_event(Event::Empty(t))?;
        w.write_event(Event::End(BytesEnd::new("ScalarVariable")))?;
    }
    w.write_event(Event::End(BytesEnd::new("ModelVariables")))?;

    let s = &iface.structure;
    let empty = BTreeSet::new();
    w.write_event(Event::Start(BytesStart::new("ModelStructure")))?;
    w.write_event(Event::Start(BytesStart::new("Outputs")))?;
    for (index, v) in table.iter().enumerate() {
        if v.causality != Causality::Output {
            continue;
        }
        let deps = match v.role {
            // A state exposed as an output is known itself: it depends on no other known.
            Role::State(_) => &empty,
            Role::Output(_) => &s.p_sl,
            Role::Quantity(i) => &s.quantities[i],
            _ => continue,
        };
        unknown(&mut w, index, Some(deps))?;
    }
    w.write_event(Event::End(BytesEnd::new("Outputs")))?;
    w.write_event(Event::Start(BytesStart::new("Derivatives")))?;
    for (index, v) in table.iter().enumerate() {
        if let Role::Derivative(i) = v.role {
            unknown(&mut w, index, Some(&s.derivatives[i]))?;
        }
    }
    w.write_event(Event::End(BytesEnd::new("Derivatives")))?;
    w.write_event(Event::Start(BytesStart::new("InitialUnknowns")))?;
    for (index, v) in table.iter().enumerate() {
        if v.initial != Some(Initial::Calculated) {
            continue;
        }
        let deps: BTreeSet<usize> = match v.role {
            Role::Output(_) => s.p_sl.union(&s.p_sl_params).copied().collect(),
            Role::Quantity(i) => s.quantities[i]
                .union(&s.quantity_params[i])
                .copied()
                .collect(),
            Role::Derivative(i) => s.derivatives[i]
                .union(&s.derivative_params[i])
                .copied()
                .collect(),
            _ => continue,
        };
        unknown(&mut w, index, Some(&deps))?;
    }
    w.write_event(Event::End(BytesEnd::new("InitialUnknowns")))?;
    w.write_event(Event::End(BytesEnd::new("ModelStructure")))?;
    w.write_event(Event::End(BytesEnd::new("fmiModelDescription")))?;
    let mut text =
        String::from_utf8(w.into_inner()).map_err(|e| std::io::Error::other(e.to_string()))?;
    text.push('\n');
    Ok(text)
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Writes `documentation/index.html`: variables, units, the bad-input policy, capabilities.
#[must_use]
pub fn documentation_html(iface: &Interface) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ies.fmu</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:auto}} td,th{{border:1px solid #ccc;padding:2px 6px}} table{{border-collapse:collapse}}</style>
</head><body>
<h1>ies.fmu: integrated energy system plant (FMI 2.0, Co-Simulation and Model Exchange)</h1>
<p>GUID <code>{guid}</code>. The plant is the 23-state model of the project's plant specification
(plant-model crate), after Wu, Yin, Pan and Liu, <i>Distributed economic predictive control of
integrated energy systems</i>: dx/dt = f(x, u, z, w), y = h(x, u, z, w) (paper eq. 1).
Start values are the Newton-solved nominal equilibrium of the calibrated parameters (paper Table 1).</p>

<h2>Capabilities</h2>
<ul>
<li>Co-Simulation (main interface) and Model Exchange in one binary, <code>binaries/linux64/ies.so</code>.</li>
<li><code>fmi2DoStep</code> integrates with an adaptive Dormand&ndash;Prince 5(4) method (plant_model::Integrator),
relative tolerance {rtol:e} unless <code>fmi2SetupExperiment</code> defines one; the plant's time constants range
from 0.8 s to 18000 s. Inputs are held constant over a step (zero-order hold); changes of z act from the
communication point at which they are set.</li>
<li><code>canHandleVariableCommunicationStepSize</code>, <code>canGetAndSetFMUstate</code>,
<code>canSerializeFMUstate</code> (the state includes time, inputs, parameters and the integrator's step-size memory),
<code>providesDirectionalDerivative</code> (exact, forward-mode automatic differentiation of the model).</li>
<li>Any number of instances per process, in any threads (no global state); <code>fmi2Reset</code>.</li>
<li>No event indicators; <code>canInterpolateInputs=false</code>, <code>maxOutputDerivativeOrder=0</code>,
no asynchronous steps (<code>fmi2CancelStep</code> always returns fmi2Error).</li>
</ul>

<h2>Bad-input policy</h2>
<ul>
<li>NaN or infinite value for any variable, seed or time: <b>fmi2Error</b>, value rejected.</li>
<li>Continuous inputs u outside [min, max] of the table below: <b>clamped</b> to the bound,
<b>fmi2Warning</b> naming the variable; an excess within 1e-9 &middot; (1 + |bound|) of the bound (rounding) is
taken as the bound with fmi2OK. The accepted range of u is the hull of 0 (unit off) and the operating range
z&middot;[u_min, u_max]; staying within the operating range is the controller's job.</li>
<li>Disturbances w (t_a, S_ra, P_d, Q_o) outside their physical range [min, max]: <b>fmi2Error</b>, value
rejected (bad data, never clamped; the same rounding allowance).</li>
<li>States have a physical range [min, max] (beyond any climate or circuit the model represents). Set outside it:
<b>fmi2Error</b>. A step whose end state lies outside it (beyond a slack of {slack:e} times the state's typical
magnitude): <b>fmi2Discard</b> naming the state, and the state stays at the communication point.</li>
<li>Integer inputs z other than 0 or 1: <b>fmi2Error</b>, value rejected.</li>
<li>States (settable before <code>fmi2ExitInitializationMode</code>; in Model Exchange also in event and
continuous-time mode, like <code>fmi2SetContinuousStates</code>) and parameters (fixed: settable before
<code>fmi2ExitInitializationMode</code> only, finite and positive): otherwise <b>fmi2Error</b>, value rejected.
The initial point must satisfy 0 &lt; C_sot &lt; 1 (checked at <code>fmi2ExitInitializationMode</code>).</li>
<li>Unknown value references, a value reference of the wrong type, setting a calculated variable: <b>fmi2Error</b>.</li>
<li>A call not allowed in the current state (FMI 2.0 state machine, as in the Reference FMUs), a function of the
other interface, NULL pointers, wrong array lengths: <b>fmi2Error</b> with "illegal call sequence" or the reason.</li>
<li><code>fmi2Instantiate</code> with an empty name, an unknown fmuType or a GUID other than the one above: NULL, logged.</li>
<li><code>fmi2DoStep</code> whose currentCommunicationPoint differs from the FMU's time by more than
1e-9&middot;max(1, |t|), a step size that is not positive or longer than {max_h} s, or a step past stopTime:
<b>fmi2Error</b>. If the integrator cannot complete a step (the state leaves the model's domain, the step size falls
below its minimum or stops advancing the time, more than {max_steps} integrator steps), <b>fmi2Discard</b> with the
cause and the state stays at the communication point (<code>fmi2GetRealStatus(fmi2LastSuccessfulTime)</code> tells
where).</li>
<li>An FMU state restored by <code>fmi2SetFMUstate</code> or <code>fmi2DeSerializeFMUstate</code> passes the same
checks as the live calls (inputs and disturbances within [min, max], states within their physical range, z in {{0, 1}},
tolerance in (0, 1), ordered finite times, parameters finite and positive); the serialized form stores no
integrator settings: tolerances and step limits are re-derived from the tolerance and the parameters. Otherwise
<b>fmi2Error</b> naming the field.</li>
<li>An FMU state belongs to the instance that created it (another instance's, a freed or a foreign pointer:
<b>fmi2Error</b>, never dereferenced); move states between instances in serialized form. States not freed by the
importer are freed by <code>fmi2FreeInstance</code>.</li>
<li>After fmi2Error the instance only accepts getters, <code>fmi2SetFMUstate</code> (roll back),
<code>fmi2Reset</code> and <code>fmi2FreeInstance</code>. An internal panic is caught at the boundary and reported as
fmi2Error; other instances are unaffected.</li>
<li>All messages go through the logger callback (never stdout/stderr); <code>%</code> is sent as <code>%%</code> because
importers treat the message as a printf format.</li>
</ul>

<h2>Variables</h2>
<p>Note: <code>t_br</code> (vr 122) is both the state x23 and the controlled output y2; it is exposed once.</p>
<table><tr><th>name</th><th>vr</th><th>causality</th><th>variability</th><th>unit</th><th>min</th><th>max</th><th>start</th><th>out-of-range policy</th><th>description</th></tr>
"#,
        guid = iface.guid,
        rtol = DEFAULT_RTOL,
        slack = crate::state_check::STATE_SLACK,
        max_h = crate::instance::MAX_COMMUNICATION_STEP,
        max_steps = plant_model::integrate::MAX_STEPS_PER_CALL,
    );
    for v in &iface.table {
        let bound = |x: f64| {
            if x.is_finite() {
                real(x)
            } else {
                String::new()
            }
        };
        let start = match v.start {
            Some(Start::Real(s)) => real(s),
            Some(Start::Integer(s)) => s.to_string(),
            None => String::new(),
        };
        let policy = match (v.causality, v.range_policy) {
            (Causality::Output | Causality::Local, _) if !matches!(v.role, Role::State(_)) => {
                "not settable"
            }
            (_, RangePolicy::Clamp) => "clamp, fmi2Warning",
            (_, RangePolicy::Reject) => "reject, fmi2Error",
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            html_escape(&v.name),
            v.vr,
            v.causality.as_str(),
            v.variability.as_str(),
            v.unit.unwrap_or("1"),
            bound(v.min),
            bound(v.max),
            start,
            policy,
            html_escape(&v.description)
        );
    }
    h.push_str("</table>\n");
    if iface.build == Build::FaultInjection {
        let _ = write!(
            h,
            "<h2>Fault injection (this test build only)</h2>\n<p>At <code>fmi2Instantiate</code> this binary reads the \
environment variable <code>{env}</code>: <code>discard@T</code> (the step passing t = T s returns fmi2Discard), \
<code>error@T</code> (fmi2Error), <code>nan@T</code> (from t = T s P_sl reads NaN with fmi2OK), <code>stall@T[:S]</code> \
(that step sleeps S s, default {stall} s, once), <code>panic@T</code> (that step panics; reported as fmi2Error). \
Unset or empty: no fault. Anything else: fmi2Instantiate fails. <code>ies.fmu</code> never reads it.</p>\n",
            env = crate::fault::ENV,
            stall = crate::fault::DEFAULT_STALL_S,
        );
    }
    h.push_str("</body></html>\n");
    h
}
