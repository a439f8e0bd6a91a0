//! P1's coordination rounds on the in-process plant model (Case 1 of the default day,
//! c = 0.25), one CSV line per sample, round and fast agent: the agent's cost before and after
//! the round, the termination test's measure, whether it settled, its own move and what the
//! others receive (in half-widths of the 13h iteration bound), and its solution's defect.
//!
//! ```text
//! cargo run --release -p controllers --example dempc_rounds -- START_H HOURS OUT.csv [jacobi]
//! ```
//!
//! Defaults: 13 h, a quarter of an hour, `rounds.csv`, P1's default settings (`jacobi`: the
//! plain exchange instead of the convex combination). It prints the window's E_p and E_t (summed
//! from the second sample on), the rounds per sample and the fallbacks.

mod common;

use std::fs::File;
use std::io::{BufWriter, Write};

use common::{default_day, DayStart};
use controllers::closed_loop::Measurement;
use controllers::closed_loop::{run_on_plant, Action, ControlError, Controller, Decision};
use controllers::dempc::{Dempc, DempcSettings, Exchange, RoundTrace};

/// The DEMPC with every round written to `out`.
struct Traced {
    dempc: Dempc,
    out: BufWriter<File>,
    error: Option<std::io::Error>,
}

impl Controller for Traced {
    fn name(&self) -> &str {
        self.dempc.name()
    }

    fn act(&mut self, m: &Measurement) -> Result<(Action, Decision), ControlError> {
        let (out, error) = (&mut self.out, &mut self.error);
        self.dempc.act_traced(m, &mut |r: RoundTrace<'_>| {
            for (j, a) in r.agents.iter().enumerate() {
                let line = writeln!(
                    out,
                    "{},{},{j},{},{},{},{},{},{},{},{}",
                    r.t,
                    r.round,
                    a.cost_before,
                    a.cost,
                    a.change,
                    u8::from(a.settled),
                    a.step,
                    a.exchanged,
                    a.defect,
                    u8::from(r.last)
                );
                if let Err(e) = line {
                    error.get_or_insert(e);
                }
            }
        })
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let start_h: f64 = args.first().map_or(Ok(13.0), |s| s.parse())?;
    let hours: f64 = args.get(1).map_or(Ok(0.25), |s| s.parse())?;
    let path = args.get(2).map_or("rounds.csv", String::as_str);
    let mut settings = DempcSettings::default();
    match args.get(3).map(String::as_str) {
        None => {}
        Some("jacobi") => settings.exchange = Exchange::Jacobi,
        Some(other) => return Err(format!("unknown exchange {other}").into()),
    }

    let DayStart {
        plant,
        setup,
        x0,
        before,
        t0,
        step,
        steps,
    } = default_day(start_h, hours, true)?;

    let mut out = BufWriter::new(File::create(path)?);
    writeln!(
        out,
        "t,round,agent,cost_before,cost,change,settled,step,exchanged,defect,last"
    )?;
    let mut traced = Traced {
        dempc: Dempc::with_settings(&setup, settings)?,
        out,
        error: None,
    };
    let records = run_on_plant(
        &plant,
        &setup.realization,
        x0,
        before,
        &mut traced,
        t0,
        steps,
        step,
    )?;
    if let Some(e) = traced.error.take() {
        return Err(e.into());
    }
    traced.out.flush()?;
    let (mut e_p, mut e_t) = (0.0, 0.0);
    for r in records.iter().skip(1) {
        let target = (1.0 + setup.realization.xi(r.t)) * setup.schedule.baseline_at(r.t);
        e_p += (r.y[0] - target).abs();
        let [lo, hi] = setup.scenario.comfort.band(r.t);
        e_t += (lo - r.y[1]).max(r.y[1] - hi).max(0.0);
    }
    println!("E_p {e_p:.3} kW, E_t {e_t:.4} K (samples 1..)");
    let rounds: u32 = records.iter().map(|r| r.decision.iterations).sum();
    let fallbacks: u32 = records.iter().map(|r| r.decision.fallbacks).sum();
    println!(
        "{} samples, {:.2} rounds per sample, {fallbacks} fallbacks; rounds in {path}",
        records.len(),
        f64::from(rounds) / records.len() as f64
    );
    Ok(())
}
