//! `ies federate --local`: a broker on 127.0.0.1 in this process and every federate as its own
//! child process, watched until all have exited; for a study of several controllers, one
//! federation after the other around the same plant process ([`run_staged`]). When one fails, the others get the
//! federation's timeout (plus a margin) to notice and exit on their own, then the ones left are
//! killed: nothing outlives the command.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use crate::helics::{Helics, HelicsError};
use crate::ports::{PortBlock, PortError};

/// Errors of a local federation.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    /// The broker.
    #[error("broker: {0}")]
    Broker(#[from] HelicsError),
    /// The federation's ports.
    #[error("ports: {0}")]
    Port(#[from] PortError),
    /// A federation has more federates than its block has ports for.
    #[error(
        "the federation {name:?} has {federates} federates, its ports {ports:?} are for {fit}"
    )]
    Crowded {
        /// The federation.
        name: String,
        /// Its federates.
        federates: usize,
        /// Its ports.
        ports: std::ops::RangeInclusive<u16>,
        /// Federates the ports are for.
        fit: usize,
    },
    /// A child could not be started.
    #[error("starting {label}: {source}")]
    Spawn {
        /// The federate.
        label: String,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// Federates failed.
    #[error("{}", .0.join("; "))]
    Failed(Vec<String>),
}

/// The line a federate prints on stdout once its set-up is built (the day-ahead plan is a MILP
/// with a wall-clock limit: the children plan one after the other, not all at once on shared
/// cores).
pub const READY: &str = "ies-federate: ready";

/// One child process.
#[derive(Debug, Clone)]
pub struct ChildSpec {
    /// Its name in reports (the federate's role).
    pub label: String,
    /// The program.
    pub program: PathBuf,
    /// Its arguments.
    pub args: Vec<String>,
}

/// How each child ended.
#[derive(Debug, Clone)]
pub struct ChildReport {
    /// The federate.
    pub label: String,
    /// Its exit status (None: killed by the watchdog).
    pub status: Option<ExitStatus>,
    /// Its peak resident memory, kB (VmHWM as last read).
    pub peak_rss_kb: u64,
    /// Wall time until it exited.
    pub wall: Duration,
}

/// A `/proc/<pid>/status` field in kB (`VmHWM`: peak resident memory; `VmRSS`: now).
fn status_kb(pid: &str, field: &str) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix(field))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

fn peak_rss_kb(pid: u32) -> Option<u64> {
    status_kb(&pid.to_string(), "VmHWM:")
}

/// A local federation's end.
#[derive(Debug, Clone)]
pub struct LocalRun {
    /// How each child ended.
    pub children: Vec<ChildReport>,
    /// The largest sum of resident memory of this process (the broker) and every child at
    /// one instant, kB, sampled every 50 ms.
    pub peak_tree_rss_kb: u64,
    /// Wall time from the broker's start to the last child's exit.
    pub wall: Duration,
}

/// One federation of a local run: its ports and the federates it starts besides the lead (the
/// plant, which joins every federation of the run in turn).
#[derive(Debug)]
pub struct Stage {
    /// What the lead's ready line names when it is about to join this federation (`READY
    /// NAME`; the first stage also answers a bare [`READY`]).
    pub name: String,
    /// The federation's ports on 127.0.0.1: its broker's and its federates'.
    pub ports: PortBlock,
    /// The federates of this federation besides the lead.
    pub children: Vec<ChildSpec>,
}

/// Starts a zmq broker for `children.len()` federates on 127.0.0.1 inside `ports`, runs every
/// child and waits for all, starting each once the one before is [`READY`] (at most
/// `ready_timeout`). After the first failure the others have `grace` to exit before they are
/// killed.
pub fn run_local(
    helics: &Helics,
    ports: PortBlock,
    children: &[ChildSpec],
    grace: Duration,
    ready_timeout: Duration,
) -> Result<LocalRun, LaunchError> {
    let Some((lead, rest)) = children.split_first() else {
        return Err(LaunchError::Failed(vec!["no federate to run".into()]));
    };
    let stage = Stage {
        name: String::new(),
        ports,
        children: rest.to_vec(),
    };
    run_staged(helics, lead, &[stage], grace, ready_timeout)
}

/// A started child and the ready lines it prints (the text after [`READY`]).
fn spawn(c: &ChildSpec) -> std::io::Result<(Child, mpsc::Receiver<String>)> {
    let mut child = Command::new(&c.program)
        .args(&c.args)
        .stdout(Stdio::piped())
        .spawn()?;
    let out = child
        .stdout
        .take()
        .ok_or_else(|| std::io::Error::other("no stdout"))?;
    let (tx, rx) = mpsc::channel();
    // Passes the child's stdout through, but for its ready lines.
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            match line.strip_prefix(READY) {
                Some(rest) if rest.is_empty() || rest.starts_with(' ') => {
                    let _ = tx.send(rest.trim().to_string());
                }
                _ => println!("{line}"),
            }
        }
    });
    Ok((child, rx))
}

/// [`run_local`] for a lead federate that joins several federations one after the other (the
/// plant of a study of several controllers): each stage's broker and federates start when the
/// lead says it is about to join that stage (its ready line names the stage), each federate
/// once the one before is [`READY`] (at most `ready_timeout`). After the first failure the
/// others have `grace` to exit before they are killed; stages not started by then never are.
pub fn run_staged(
    helics: &Helics,
    lead: &ChildSpec,
    stages: &[Stage],
    grace: Duration,
    ready_timeout: Duration,
) -> Result<LocalRun, LaunchError> {
    let federates = |s: &Stage| s.children.len() + 1;
    for s in stages {
        if federates(s) > s.ports.federates() {
            return Err(LaunchError::Crowded {
                name: s.name.clone(),
                federates: federates(s),
                ports: s.ports.range(),
                fit: s.ports.federates(),
            });
        }
    }
    let broker_of = |s: &Stage| {
        helics.broker(
            "zmq",
            &format!("ies_broker_{}", s.ports.broker_port()),
            &s.ports.broker_options(federates(s)),
        )
    };
    let mut brokers = Vec::with_capacity(stages.len());
    // The first stage's broker before the lead, which usually joins it first.
    if let Some(s) = stages.first() {
        brokers.push((0, broker_of(s)?));
    }
    let start = Instant::now();
    let mut labels = vec![lead.label.clone()];
    let mut first_child = Vec::with_capacity(stages.len());
    for s in stages {
        first_child.push(labels.len());
        labels.extend(s.children.iter().map(|c| c.label.clone()));
    }
    let mut reports: Vec<ChildReport> = labels
        .iter()
        .map(|label| ChildReport {
            label: label.clone(),
            status: None,
            peak_rss_kb: 0,
            wall: Duration::ZERO,
        })
        .collect();
    let mut started = vec![false; labels.len()];
    let mut running: Vec<(usize, Child)> = Vec::new();
    let kill_all = |running: Vec<(usize, Child)>| {
        for (_, mut ch) in running {
            let _ = ch.kill();
            let _ = ch.wait();
        }
    };
    let lead_ready = match spawn(lead) {
        Ok((child, rx)) => {
            running.push((0, child));
            started[0] = true;
            rx
        }
        Err(source) => {
            return Err(LaunchError::Spawn {
                label: lead.label.clone(),
                source,
            })
        }
    };
    let mut stage_started = vec![false; stages.len()];
    let mut first_failure: Option<Instant> = None;
    let mut peak_tree_rss_kb = 0;
    while !running.is_empty() {
        // The lead is about to join a stage: its broker and federates.
        while first_failure.is_none() {
            let Ok(name) = lead_ready.try_recv() else {
                break;
            };
            let stage = if name.is_empty() {
                Some(0)
            } else {
                stages.iter().position(|s| s.name == name)
            };
            let Some(s) = stage.filter(|&s| s < stages.len() && !stage_started[s]) else {
                continue;
            };
            stage_started[s] = true;
            if !brokers.iter().any(|(b, _)| *b == s) {
                match broker_of(&stages[s]) {
                    Ok(b) => brokers.push((s, b)),
                    Err(e) => {
                        kill_all(running);
                        return Err(e.into());
                    }
                }
            }
            for (j, c) in stages[s].children.iter().enumerate() {
                match spawn(c) {
                    Ok((child, rx)) => {
                        let i = first_child[s] + j;
                        running.push((i, child));
                        started[i] = true;
                        // A child that fails before it is ready is seen by the watchdog below.
                        let _ = rx.recv_timeout(ready_timeout);
                    }
                    Err(source) => {
                        kill_all(running);
                        return Err(LaunchError::Spawn {
                            label: c.label.clone(),
                            source,
                        });
                    }
                }
            }
        }
        let tree: u64 = running
            .iter()
            .filter_map(|(_, c)| status_kb(&c.id().to_string(), "VmRSS:"))
            .sum::<u64>()
            + status_kb("self", "VmRSS:").unwrap_or(0);
        peak_tree_rss_kb = peak_tree_rss_kb.max(tree);
        let mut still = Vec::with_capacity(running.len());
        for (i, mut child) in running {
            if let Some(kb) = peak_rss_kb(child.id()) {
                reports[i].peak_rss_kb = reports[i].peak_rss_kb.max(kb);
            }
            match child.try_wait() {
                Ok(Some(status)) => {
                    reports[i].status = Some(status);
                    reports[i].wall = start.elapsed();
                    if !status.success() && first_failure.is_none() {
                        first_failure = Some(Instant::now());
                    }
                }
                Ok(None) => still.push((i, child)),
                Err(_) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    reports[i].wall = start.elapsed();
                    first_failure.get_or_insert_with(Instant::now);
                }
            }
        }
        running = still;
        if first_failure.is_some_and(|f| f.elapsed() > grace) {
            for (i, child) in &mut running {
                let _ = child.kill();
                let _ = child.wait();
                reports[*i].wall = start.elapsed();
            }
            running.clear();
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    // The federates are gone; the brokers leave with them.
    for (_, broker) in brokers {
        let _ = broker.wait_for_disconnect(Duration::from_secs(5));
    }
    let failed: Vec<String> = reports
        .iter()
        .zip(&started)
        .filter(|(r, _)| !r.status.is_some_and(|s| s.success()))
        .map(|(r, &started)| match r.status {
            Some(s) => format!("{} exited with {s}", r.label),
            None if started => format!("{} was killed after the federation failed", r.label),
            None => format!("{} was never started", r.label),
        })
        .collect();
    if failed.is_empty() {
        Ok(LocalRun {
            children: reports,
            peak_tree_rss_kb,
            wall: start.elapsed(),
        })
    } else {
        Err(LaunchError::Failed(failed))
    }
}
