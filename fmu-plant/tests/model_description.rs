//! The committed `modelDescription/modelDescription.xml` is exactly what the generator writes,
//! its GUID is the one compiled into the binary, and its ModelStructure matches the model.
#![allow(unsafe_code)]

mod common;

use std::collections::BTreeMap;

use ies::model_description::{model_description_xml, Interface};
use quick_xml::events::Event;
use quick_xml::Reader;

fn committed() -> String {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../modelDescription/modelDescription.xml"
    );
    std::fs::read_to_string(path)
        .expect("modelDescription/modelDescription.xml (run `cargo xtask fmu`)")
}

#[test]
fn regenerating_gives_the_committed_bytes() {
    let iface = Interface::default_plant().unwrap();
    let fresh = model_description_xml(&iface).unwrap();
    assert!(
        fresh == committed(),
        "modelDescription/modelDescription.xml is stale: run `cargo xtask fmu` and commit it"
    );
    // Deterministic: a second generation is identical too.
    assert_eq!(
        fresh,
        model_description_xml(&Interface::default_plant().unwrap()).unwrap()
    );
}

/// `(index, dependencies)` of each `Unknown` of a ModelStructure section.
type Unknowns = Vec<(usize, Option<Vec<usize>>)>;

struct Parsed {
    guid: String,
    names: Vec<String>,
    causality: Vec<String>,
    /// `min`, `max` and `start` of each variable's type element (`Real`, `Integer`).
    ranges: Vec<[Option<f64>; 3]>,
    sections: BTreeMap<String, Unknowns>,
}

fn parse(xml: &str) -> Parsed {
    let mut reader = Reader::from_str(xml);
    let mut p = Parsed {
        guid: String::new(),
        names: vec![],
        causality: vec![],
        ranges: vec![],
        sections: BTreeMap::new(),
    };
    let mut section = String::new();
    loop {
        match reader.read_event().unwrap() {
            Event::Eof => break,
            Event::Start(e) | Event::Empty(e) => {
                let tag = e.name().as_ref().to_owned();
                let attr = |k: &str| {
                    e.attributes()
                        .filter_map(Result::ok)
                        .find(|a| a.key.as_ref() == k)
                        .map(|a| {
                            a.normalized_value(quick_xml::XmlVersion::Explicit1_0)
                                .unwrap()
                                .into_owned()
                        })
                };
                match tag.as_str() {
                    "fmiModelDescription" => p.guid = attr("guid").unwrap(),
                    "ScalarVariable" => {
                        p.names.push(attr("name").unwrap());
                        p.causality.push(attr("causality").unwrap());
                    }
                    "Real" | "Integer" => {
                        let number = |k: &str| attr(k).map(|v| v.parse::<f64>().unwrap());
                        p.ranges
                            .push([number("min"), number("max"), number("start")]);
                    }
                    "Outputs" | "Derivatives" | "InitialUnknowns" => section = tag.clone(),
                    "Unknown" => {
                        let index: usize = attr("index").unwrap().parse().unwrap();
                        let deps = attr("dependencies")
                            .map(|d| d.split_whitespace().map(|s| s.parse().unwrap()).collect());
                        p.sections
                            .entry(section.clone())
                            .or_default()
                            .push((index, deps));
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    p
}

#[test]
fn every_input_and_output_declares_its_physical_range() {
    let p = parse(&committed());
    assert_eq!(p.ranges.len(), p.names.len());
    let mut declared = 0;
    for ((name, causality), [min, max, start]) in p.names.iter().zip(&p.causality).zip(&p.ranges) {
        if causality != "input" && causality != "output" {
            continue;
        }
        let (Some(min), Some(max)) = (min, max) else {
            panic!("{causality} {name} has no min and max: {min:?} {max:?}");
        };
        assert!(min.is_finite() && max.is_finite() && min < max, "{name}");
        if let Some(start) = start {
            assert!(
                min <= start && start <= max,
                "{name}: start {start} outside [{min}, {max}]"
            );
        }
        declared += 1;
    }
    // 7 u, 4 w, 4 z, 23 states, P_sl and the 28 unit quantities.
    assert_eq!(declared, 7 + 4 + 4 + 23 + 1 + 28);
}

#[test]
fn the_binary_accepts_the_committed_guid() {
    let p = parse(&committed());
    let fmu = common::Fmu::load();
    let (inst, log) = common::Instance::try_new(&fmu, "guid", 1, &p.guid);
    assert!(
        inst.is_some(),
        "the binary refused the XML's GUID: {}",
        log.dump()
    );
    let mut other = p.guid.clone();
    other.replace_range(
        1..2,
        if other.as_bytes()[1] == b'0' {
            "1"
        } else {
            "0"
        },
    );
    assert!(common::Instance::try_new(&fmu, "guid", 1, &other)
        .0
        .is_none());
}

#[test]
fn model_structure_is_complete_and_follows_the_model() {
    let p = parse(&committed());
    let index = |name: &str| p.names.iter().position(|n| n == name).unwrap() + 1;
    let deps_of = |section: &str, name: &str| -> Vec<usize> {
        p.sections[section]
            .iter()
            .find(|(i, _)| *i == index(name))
            .and_then(|(_, d)| d.clone())
            .unwrap_or_else(|| panic!("{name} in {section}"))
    };
    // Exactly one Outputs entry per output, in index order; names unique.
    let outputs: Vec<usize> = (0..p.names.len())
        .filter(|&i| p.causality[i] == "output")
        .map(|i| i + 1)
        .collect();
    let listed: Vec<usize> = p.sections["Outputs"].iter().map(|(i, _)| *i).collect();
    assert_eq!(outputs, listed);
    let mut names = p.names.clone();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), p.names.len());
    assert_eq!(p.sections["Derivatives"].len(), 23);
    for section in p.sections.values() {
        for (_, deps) in section {
            for d in deps.iter().flatten() {
                assert!(*d >= 1 && *d <= p.names.len());
            }
        }
    }
    // Spec section 2: f17 = dC_soc/dt depends only on I_ba; f2 on G_H2 and G_ff.
    assert_eq!(deps_of("Derivatives", "der(C_soc)"), vec![index("I_ba")]);
    assert_eq!(
        deps_of("Derivatives", "der(G_H2)"),
        vec![index("G_ff"), index("G_H2")]
    );
    // Building temperature (paper eq. 8): depends on t_a, Q_o and the supplied cooling (G_ab).
    let bld = deps_of("Derivatives", "der(t_br)");
    for known in ["t_a", "Q_o", "G_ab", "t_br", "t_re", "z_st"] {
        assert!(
            bld.contains(&index(known)),
            "der(t_br) should depend on {known}"
        );
    }
    assert!(!bld.contains(&index("G_ff")));
    // y1 = P_sl (paper eq. 14) depends on the compressor speed and the pump flows, not on G_ff.
    let p_sl = deps_of("Outputs", "P_sl");
    for known in ["N_ec", "G_ab", "S_ra", "P_d", "I_f", "I_ba", "z_fc"] {
        assert!(
            p_sl.contains(&index(known)),
            "P_sl should depend on {known}"
        );
    }
    assert!(!p_sl.contains(&index("G_ff")));
    // Structural dependencies that vanish at the nominal point are kept (spec 6.2).
    assert!(deps_of("Derivatives", "der(I_ba)").contains(&index("C_soc")));
    // States as outputs depend on nothing else; InitialUnknowns of derivatives include parameters.
    assert_eq!(deps_of("Outputs", "t_br"), Vec::<usize>::new());
    assert!(deps_of("InitialUnknowns", "der(t_br)").contains(&index("C_br")));
}
