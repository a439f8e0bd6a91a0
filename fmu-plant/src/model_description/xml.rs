//! `modelDescription.xml` (FMI 2.0.5 §2.2) with its unit definitions.

use std::collections::BTreeSet;

use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};
use quick_xml::Writer;

use super::{real, Build, DescriptionError, Interface, MODEL_IDENTIFIER};
use crate::instance::DEFAULT_RTOL;
use crate::logger::CATEGORIES;
use crate::variables::{self, Causality, Initial, Role, Start};

/// SI decomposition of a unit: `(kg, m, s, A, K, mol, rad, factor, offset)`.
pub type BaseUnit = ([i32; 7], f64, f64);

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
