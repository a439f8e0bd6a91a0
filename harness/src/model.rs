//! `ies model`: the plant at its nominal point (plant-model issue).
//!
//! Prints the Newton-solved nominal equilibrium with every state, input, disturbance, output and
//! unit quantity; the time constants of each state (diagonal -1/J_ii, eigen/participation, and
//! the characteristic time of the integrators); and the exact Jacobians A, B, C, D, where B and
//! D are taken over the paper's augmented input u_g = [u; w].

use std::collections::BTreeMap;
use std::io::Write;

use plant_model::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS, OUTPUTS, STATES};
use plant_model::{analysis, ModelError, Plant, QUANTITIES};
use serde::Serialize;

/// Arguments of `ies model`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print one JSON object instead of tables.
    #[arg(long)]
    json: bool,
}

/// Errors of `ies model`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The model failed.
    #[error("plant model")]
    Model(#[from] ModelError),
    /// Writing the report failed.
    #[error("writing the report")]
    Io(#[from] std::io::Error),
    /// Encoding JSON failed.
    #[error("encoding JSON")]
    Json(#[from] serde_json::Error),
}

#[derive(Debug, Serialize)]
struct TimeConstant {
    #[serde(skip_serializing_if = "Option::is_none")]
    diagonal: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    eigen: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    characteristic: Option<f64>,
}

#[derive(Debug, Serialize)]
struct Matrix {
    rows: Vec<&'static str>,
    columns: Vec<&'static str>,
    /// Row-major entries.
    data: Vec<Vec<f64>>,
}

#[derive(Debug, Serialize)]
struct Jacobian {
    #[serde(rename = "A")]
    a: Matrix,
    #[serde(rename = "B")]
    b: Matrix,
    #[serde(rename = "C")]
    c: Matrix,
    #[serde(rename = "D")]
    d: Matrix,
}

#[derive(Debug, Serialize)]
struct Report {
    nominal: BTreeMap<&'static str, f64>,
    units: BTreeMap<&'static str, &'static str>,
    time_constants: BTreeMap<&'static str, TimeConstant>,
    jacobian: Jacobian,
}

fn matrix(
    m: &nalgebra::DMatrix<f64>,
    rows: Vec<&'static str>,
    columns: Vec<&'static str>,
) -> Matrix {
    Matrix {
        rows,
        columns,
        data: (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect())
            .collect(),
    }
}

fn report(plant: &Plant) -> Result<Report, ModelError> {
    let op = plant.nominal()?;
    let ev = plant.evaluate_checked(&op.x, &op.u, &op.z, &op.w)?;
    let mut nominal = BTreeMap::new();
    let mut units = BTreeMap::new();
    let mut put = |spec: &plant_model::VarSpec, value: f64| {
        nominal.insert(spec.name, value);
        units.insert(spec.name, spec.unit);
    };
    STATES.iter().zip(op.x).for_each(|(s, v)| put(s, v));
    INPUTS.iter().zip(op.u).for_each(|(s, v)| put(s, v));
    INTEGER_INPUTS
        .iter()
        .zip(op.z)
        .for_each(|(s, v)| put(s, f64::from(v)));
    DISTURBANCES.iter().zip(op.w).for_each(|(s, v)| put(s, v));
    OUTPUTS.iter().zip(ev.y).for_each(|(s, v)| put(s, v));
    QUANTITIES
        .iter()
        .zip(ev.q.values())
        .for_each(|(s, v)| put(s, v));

    let j = plant.jacobians(&op);
    let diagonal = analysis::diagonal_time_constants(&j.a);
    let eigen = analysis::eigen_time_constants(&j.a);
    let characteristic = plant.characteristic_times();
    let time_constants = STATES
        .iter()
        .enumerate()
        .map(|(i, s)| {
            (
                s.name,
                TimeConstant {
                    diagonal: diagonal[i],
                    eigen: eigen[i],
                    characteristic: characteristic[i],
                },
            )
        })
        .collect();
    let x_names: Vec<_> = STATES.iter().map(|s| s.name).collect();
    let g_names: Vec<_> = INPUTS.iter().chain(&DISTURBANCES).map(|s| s.name).collect();
    let y_names: Vec<_> = OUTPUTS.iter().map(|s| s.name).collect();
    Ok(Report {
        nominal,
        units,
        time_constants,
        jacobian: Jacobian {
            a: matrix(&j.a, x_names.clone(), x_names.clone()),
            b: matrix(&j.b, x_names.clone(), g_names.clone()),
            c: matrix(&j.c, y_names.clone(), x_names),
            d: matrix(&j.d, y_names, g_names),
        },
    })
}

fn print_tables(r: &Report, out: &mut impl Write) -> std::io::Result<()> {
    writeln!(out, "Nominal point (Newton-solved equilibrium)")?;
    let groups: [(&str, Vec<&'static str>); 6] = [
        ("states", STATES.iter().map(|s| s.name).collect()),
        ("inputs", INPUTS.iter().map(|s| s.name).collect()),
        (
            "integer inputs",
            INTEGER_INPUTS.iter().map(|s| s.name).collect(),
        ),
        (
            "disturbances",
            DISTURBANCES.iter().map(|s| s.name).collect(),
        ),
        ("outputs", OUTPUTS.iter().map(|s| s.name).collect()),
        (
            "unit quantities",
            QUANTITIES.iter().map(|s| s.name).collect(),
        ),
    ];
    for (title, names) in groups {
        writeln!(out, "\n  {title}")?;
        for name in names {
            writeln!(
                out,
                "    {name:<10} {:>16.6} {}",
                r.nominal[name], r.units[name]
            )?;
        }
    }
    writeln!(out, "\nTime constants (s)")?;
    writeln!(
        out,
        "    {:<10} {:>14} {:>14} {:>14}",
        "state", "-1/J_ii", "eigen", "characteristic"
    )?;
    let fmt = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:.4}"));
    for s in &STATES {
        let tc = &r.time_constants[s.name];
        writeln!(
            out,
            "    {:<10} {:>14} {:>14} {:>14}",
            s.name,
            fmt(tc.diagonal),
            fmt(tc.eigen),
            fmt(tc.characteristic)
        )?;
    }
    for (name, m) in [
        ("A = df/dx", &r.jacobian.a),
        ("B = df/du_g", &r.jacobian.b),
        ("C = dh/dx", &r.jacobian.c),
        ("D = dh/du_g", &r.jacobian.d),
    ] {
        writeln!(out, "\nJacobian {name}: nonzero entries")?;
        for (i, row) in m.data.iter().enumerate() {
            let entries: Vec<String> = row
                .iter()
                .enumerate()
                .filter(|(_, v)| **v != 0.0)
                .map(|(j, v)| format!("{}:{v:.4e}", m.columns[j]))
                .collect();
            writeln!(out, "    {:<8} {}", m.rows[i], entries.join(" "))?;
        }
    }
    Ok(())
}

/// Runs `ies model`.
pub fn run(args: &Args) -> Result<(), Error> {
    let r = report(&Plant::default())?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &r)?;
        writeln!(out)?;
    } else {
        print_tables(&r, &mut out)?;
    }
    Ok(())
}
