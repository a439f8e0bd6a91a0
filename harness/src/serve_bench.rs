//! `ies serve --bench`: a trivial BOPTEST client (one overwrite, the battery's power reference
//! held at 5 kW, every other input left to the day-ahead plan) against the server on
//! 127.0.0.1, 5 s steps: first one session, then several concurrent ones. Bounded: a fixed
//! number of steps per session, each session stopped at the end.
//!
//! Printed: steps per second, and per step the medians of the client's round trip, the
//! server's handling of `/advance`, the FMU step inside it and the baseline controller, with
//! the server's overhead = round trip - FMU step - baseline.

use std::fmt::Write;
use std::sync::{Arc, Barrier};
use std::time::Instant;

use serde_json::{json, Value};
use serve::stats::AdvanceTiming;
use serve::Stats;

struct Client {
    agent: ureq::Agent,
    base: String,
    testid: String,
}

fn call(
    agent: &ureq::Agent,
    method: &str,
    url: &str,
    body: Option<&Value>,
) -> Result<Value, String> {
    let res = match (method, body) {
        ("GET", _) => agent.get(url).call(),
        ("POST", Some(b)) => agent.post(url).send_json(b),
        ("PUT", Some(b)) => agent.put(url).send_json(b),
        ("PUT", None) => agent.put(url).send_empty(),
        _ => agent.post(url).send_empty(),
    };
    res.map_err(|e| format!("{method} {url}: {e}"))?
        .body_mut()
        .read_json::<Value>()
        .map_err(|e| format!("{method} {url}: reply: {e}"))
}

impl Client {
    fn select(base: &str) -> Result<Self, String> {
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(true)
            .build()
            .into();
        let v = call(
            &agent,
            "POST",
            &format!("{base}/testcases/ies/select"),
            None,
        )?;
        let testid = v["testid"]
            .as_str()
            .ok_or_else(|| format!("select gave no testid: {v}"))?
            .to_string();
        let c = Self {
            agent,
            base: base.to_string(),
            testid,
        };
        c.put("step", &json!({"step": 5}))?;
        c.put("initialize", &json!({"start_time": 0, "warmup_period": 0}))?;
        Ok(c)
    }

    fn put(&self, path: &str, body: &Value) -> Result<Value, String> {
        call(
            &self.agent,
            "PUT",
            &format!("{}/{path}/{}", self.base, self.testid),
            Some(body),
        )
    }

    /// `steps` advances; the round trip of each, s.
    fn advance(&self, steps: u64) -> Result<Vec<f64>, String> {
        let url = format!("{}/advance/{}", self.base, self.testid);
        let body = json!({"P_bar_u": 5.0, "P_bar_activate": 1});
        let mut rtt = Vec::with_capacity(steps as usize);
        for _ in 0..steps {
            let start = Instant::now();
            let v = call(&self.agent, "POST", &url, Some(&body))?;
            rtt.push(start.elapsed().as_secs_f64());
            if v["payload"]["time"].as_f64().is_none() {
                return Err(format!("advance gave no time: {}", v["message"]));
            }
        }
        Ok(rtt)
    }

    fn stop(&self) -> Result<(), String> {
        call(
            &self.agent,
            "PUT",
            &format!("{}/stop/{}", self.base, self.testid),
            None,
        )
        .map(|_| ())
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn us(s: f64) -> String {
    format!("{:8.1} us", s * 1e6)
}

fn breakdown(out: &mut String, rtt: Vec<f64>, server: &[AdvanceTiming]) {
    let sim: Vec<f64> = server.iter().map(|t| t.step.simulation_s).collect();
    let base: Vec<f64> = server.iter().map(|t| t.step.baseline_s).collect();
    let handler: Vec<f64> = server.iter().map(|t| t.handler_s).collect();
    let _ = writeln!(out, "  per step (medians over {} steps):", server.len());
    let (rtt, handler, sim, base) = (median(rtt), median(handler), median(sim), median(base));
    let _ = writeln!(out, "    client round trip       {}", us(rtt));
    let _ = writeln!(out, "    server /advance handler {}", us(handler));
    let _ = writeln!(out, "    FMU step (doStep + I/O) {}", us(sim));
    let _ = writeln!(out, "    baseline controller     {}", us(base));
    let _ = writeln!(
        out,
        "    server overhead         {}  (round trip - FMU step - baseline, of the medians)",
        us(rtt - sim - base)
    );
}

/// Runs the benchmark against the server at `base` whose timings are `stats`.
pub fn measure(base: &str, stats: &Stats, steps: u64, sessions: usize) -> Result<String, String> {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "ies serve bench: 5 s steps, {steps} steps per session, on {base}"
    );

    let one = Client::select(base)?;
    stats.take();
    let start = Instant::now();
    let rtt = one.advance(steps)?;
    let wall = start.elapsed().as_secs_f64();
    one.stop()?;
    let server = stats.take();
    let _ = writeln!(
        out,
        "1 session: {:.0} steps/s ({:.0}x real time)",
        steps as f64 / wall,
        steps as f64 * 5.0 / wall
    );
    breakdown(&mut out, rtt, &server);

    let clients: Vec<Client> = (0..sessions)
        .map(|_| Client::select(base))
        .collect::<Result<_, _>>()?;
    stats.take();
    let barrier = Arc::new(Barrier::new(sessions));
    let start = Instant::now();
    let results: Vec<Result<Vec<f64>, String>> = std::thread::scope(|s| {
        let handles: Vec<_> = clients
            .iter()
            .map(|c| {
                let b = Arc::clone(&barrier);
                s.spawn(move || {
                    b.wait();
                    c.advance(steps)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("client thread panicked".into()))
            })
            .collect()
    });
    let wall = start.elapsed().as_secs_f64();
    for c in &clients {
        c.stop()?;
    }
    let mut rtt = Vec::new();
    for r in results {
        rtt.extend(r?);
    }
    let server = stats.take();
    let total = steps as f64 * sessions as f64;
    let _ = writeln!(
        out,
        "{sessions} concurrent sessions: {:.0} steps/s in all, {:.0} per session",
        total / wall,
        total / wall / sessions as f64
    );
    breakdown(&mut out, rtt, &server);
    Ok(out)
}
