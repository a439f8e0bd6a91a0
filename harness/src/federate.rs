//! `ies federate`: the closed-loop study of `ies run` with the plant and every DEMPC agent as
//! HELICS federates ([`federation`]).
//!
//! - `--role plant|slow|fast1|fast2|fast3 --broker HOST[:PORT]`: one federate. The plant
//!   federate is `ies run`'s master with the DEMPC behind a HELICS proxy
//!   ([`federation::plant::RemoteDempc`]) and writes `ies run`'s results folder.
//! - `--local`: a broker on 127.0.0.1 in this process and the five federates as child
//!   processes of this executable.
//!
//! Every federate takes the same run arguments (`--case`, `--seed`, `--hours`, `--start-hour`):
//! each builds the day-ahead plan and the decomposition itself, deterministically.

use std::path::PathBuf;
use std::time::Duration;

use controllers::closed_loop::{ControlError, Controller};
use controllers::dempc::DempcSettings;
use controllers::problems::{Problem, Setup};
use federation::agents::{run_agent, FederateError, Run};
use federation::clock::{Clock, ClockError};
use federation::fault::{BadFault, Fault};
use federation::helics::{FederateConfig, Helics, HelicsError};
use federation::launch::{free_port, run_local, ChildSpec, LaunchError};
use federation::plant::RemoteDempc;
use federation::role::{Role, UnknownRole};
use federation::site::{Site, SiteError};
use scenario::{Case, Scenario};

use crate::interrupt::Interrupt;
use crate::progress::ProgressMode;
use crate::run::{self, Kind, Study, StudyError, STEP_S};

/// Default port of HELICS's zmq broker.
pub const DEFAULT_PORT: u16 = 23405;

/// Arguments of `ies federate`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Run one federate: plant, slow, fast1, fast2 or fast3.
    #[arg(long, conflicts_with = "local")]
    pub role: Option<String>,
    /// The broker, HOST[:PORT] (HELICS zmq; default port 23405).
    #[arg(long, default_value = "127.0.0.1")]
    pub broker: String,
    /// This machine's address as the broker reaches it (default: 127.0.0.1 for a broker on
    /// 127.0.0.1, else every interface).
    #[arg(long)]
    pub interface: Option<String>,
    /// A broker on 127.0.0.1 and every federate as its own process, on this machine.
    #[arg(long)]
    pub local: bool,
    /// The paper's case: 1 (25 % capacity) or 2 (no grid response).
    #[arg(long, default_value_t = 1)]
    pub case: u32,
    /// Controllers (the DEMPC, P1, is the federated one).
    #[arg(long, default_value = "P1")]
    pub problems: String,
    /// Seed of the real-time curves (default: the scenario's own seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder of the plant federate (default: results/case<N>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Simulated hours from the start.
    #[arg(long, default_value_t = 24.0)]
    pub hours: f64,
    /// Start of the run, hours since 00:00.
    #[arg(long, default_value_t = 0.0)]
    pub start_hour: f64,
    /// The plant FMU (default: as `ies run` finds it).
    #[arg(long)]
    pub fmu: Option<PathBuf>,
    /// Timeout of every HELICS wait inside the run, s: a dead or hanging federate is reported
    /// after it.
    #[arg(long, default_value_t = 30.0)]
    pub timeout: f64,
    /// Timeout of joining the federation, s (every federate builds its set-up first).
    #[arg(long, default_value_t = 600.0)]
    pub join_timeout: f64,
    /// Benchmark: REPEATS times the window in-process (`ies run --problems P1`) and federated
    /// (`--local`), side by side; prints the closed loops' wall time per sample and the
    /// federation's overhead per sample and per coordination round, and each federate's peak
    /// memory.
    #[arg(long, conflicts_with = "role")]
    pub bench: Option<usize>,
    /// A fault to commit, for tests: KIND@SECONDS with --role, ROLE:KIND@SECONDS with --local
    /// (KIND: die, hang, garbage, late; seconds after the run's start).
    #[arg(long)]
    pub fault: Option<String>,
}

/// Errors of `ies federate`.
#[derive(Debug, thiserror::Error)]
pub enum FederateCliError {
    /// Unusable arguments.
    #[error("{0}")]
    Usage(String),
    /// HELICS.
    #[error(transparent)]
    Helics(#[from] HelicsError),
    /// An agent federate.
    #[error(transparent)]
    Agent(#[from] FederateError),
    /// The plant federate's study.
    #[error(transparent)]
    Study(#[from] StudyError),
    /// The site.
    #[error(transparent)]
    Site(#[from] SiteError),
    /// The clock.
    #[error(transparent)]
    Clock(#[from] ClockError),
    /// The local federation.
    #[error("local federation: {0}")]
    Launch(#[from] LaunchError),
    /// A role name.
    #[error(transparent)]
    Role(#[from] UnknownRole),
    /// A fault.
    #[error(transparent)]
    Fault(#[from] BadFault),
}

/// `ies federate` from the command line.
pub fn main(args: &Args) -> Result<(), FederateCliError> {
    if let Some(repeats) = args.bench {
        return bench(args, repeats);
    }
    if args.local {
        local(args)?;
        return Ok(());
    }
    let Some(role) = &args.role else {
        return Err(FederateCliError::Usage(
            "give --role plant|slow|fast1|fast2|fast3 (one federate) or --local".into(),
        ));
    };
    let role: Role = role.parse()?;
    let fault = args.fault.as_deref().map(str::parse::<Fault>).transpose()?;
    let helics = Helics::load()?;
    let site = site(args)?;
    let connect = connect(args)?;
    let (t0, duration) = window(args)?;
    match role {
        Role::Plant => plant(args, &helics, site, connect, t0, duration),
        _ => {
            let run = Run {
                site,
                t0,
                duration,
                step: STEP_S,
                connect,
                fault,
            };
            run_agent(&helics, role, &run, ready)?;
            Ok(())
        }
    }
}

/// Tells `--local`'s launcher that this federate's set-up is built.
fn ready() {
    use std::io::Write;
    let mut out = std::io::stdout();
    let _ = writeln!(out, "{}", federation::launch::READY);
    let _ = out.flush();
}

fn site(args: &Args) -> Result<Site, FederateCliError> {
    let seed = match args.seed {
        Some(s) => s,
        None => {
            Scenario::default_day()
                .map_err(SiteError::from)?
                .generator
                .seed
        }
    };
    let site = Site {
        index: 0,
        case: args.case,
        seed,
    };
    site.capacity()?;
    Ok(site)
}

fn window(args: &Args) -> Result<(f64, f64), FederateCliError> {
    if !(args.hours > 0.0 && args.start_hour >= 0.0 && args.start_hour + args.hours <= 24.0) {
        return Err(FederateCliError::Usage(format!(
            "--start-hour {} with --hours {} must stay within the day",
            args.start_hour, args.hours
        )));
    }
    Ok((args.start_hour * 3600.0, args.hours * 3600.0))
}

fn seconds(what: &str, s: f64) -> Result<Duration, FederateCliError> {
    Duration::try_from_secs_f64(s)
        .ok()
        .filter(|d| !d.is_zero())
        .ok_or_else(|| FederateCliError::Usage(format!("{what} {s} s must be positive")))
}

/// The zmq core's options for `--broker` and `--interface`.
fn connect(args: &Args) -> Result<FederateConfig, FederateCliError> {
    let (host, port) = match args.broker.rsplit_once(':') {
        Some((h, p)) => (
            h.to_string(),
            p.parse::<u16>().map_err(|_| {
                FederateCliError::Usage(format!("--broker {}: bad port", args.broker))
            })?,
        ),
        None => (args.broker.clone(), DEFAULT_PORT),
    };
    let interface = args.interface.clone().unwrap_or_else(|| {
        if host == "127.0.0.1" || host == "localhost" {
            "127.0.0.1".into()
        } else {
            "*".into()
        }
    });
    Ok(FederateConfig {
        core_type: "zmq".into(),
        core_init: format!(
            "--broker_address=tcp://{host} --brokerport={port} --localinterface={interface} --loglevel=error"
        ),
        timeout: seconds("--timeout", args.timeout)?,
        join_timeout: seconds("--join-timeout", args.join_timeout)?,
    })
}

fn plant(
    args: &Args,
    helics: &Helics,
    site: Site,
    connect: FederateConfig,
    t0: f64,
    duration: f64,
) -> Result<(), FederateCliError> {
    let kinds = run::parse_kinds(&args.problems)?;
    if kinds != [Kind::Problem(Problem::P1)] {
        return Err(FederateCliError::Usage(format!(
            "--problems {}: the federation runs the DEMPC, P1, alone",
            args.problems
        )));
    }
    let case = Case::from_number(args.case).map_err(SiteError::from)?;
    let clock = Clock::new(t0, duration, STEP_S, DempcSettings::default().c_max)?;
    let study = Study {
        case,
        kinds,
        seeds: vec![site.seed],
        start_s: t0,
        duration_s: duration,
        fmu: run::locate_fmu(args.fmu.as_deref())?,
        out: args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("results/case{}", case.number()))),
        progress: ProgressMode::Hidden,
        jobs: Some(1),
        shard: None,
        interrupt: Interrupt::new(),
        step_timeout_s: 600.0,
    };
    let helics = helics.clone();
    let factory = move |_: Kind, _: &Setup| -> Result<Box<dyn Controller>, ControlError> {
        ready();
        RemoteDempc::connect(&helics, &site, clock, &connect)
            .map(|c| Box::new(c) as Box<dyn Controller>)
            .map_err(|e| ControlError::Failed {
                controller: "P1 (federated)".into(),
                message: e.to_string(),
            })
    };
    let out = run::execute_with(&study, &factory)?;
    println!("{}", out.out.join("tables.md").display());
    Ok(())
}

/// The arguments every federate of a local run shares.
fn shared_args(args: &Args, site: &Site, port: u16) -> Vec<String> {
    vec![
        "federate".into(),
        "--broker".into(),
        format!("127.0.0.1:{port}"),
        "--case".into(),
        args.case.to_string(),
        "--seed".into(),
        site.seed.to_string(),
        "--hours".into(),
        args.hours.to_string(),
        "--start-hour".into(),
        args.start_hour.to_string(),
        "--timeout".into(),
        args.timeout.to_string(),
        "--join-timeout".into(),
        args.join_timeout.to_string(),
    ]
}

fn local(args: &Args) -> Result<Vec<federation::launch::ChildReport>, FederateCliError> {
    let site = site(args)?;
    window(args)?;
    connect(args)?;
    let faults: Option<(Role, Fault)> = match &args.fault {
        None => None,
        Some(f) => {
            let (role, fault) = f.split_once(':').ok_or_else(|| {
                FederateCliError::Usage(format!("--fault {f}: expected ROLE:KIND@SECONDS"))
            })?;
            Some((role.parse()?, fault.parse()?))
        }
    };
    let helics = Helics::load()?;
    let port = free_port()?;
    let exe = std::env::current_exe()
        .map_err(|e| FederateCliError::Usage(format!("the path of this executable: {e}")))?;
    let fmu = run::locate_fmu(args.fmu.as_deref())?;
    let fast = DempcSettings::default().fast_horizons.len();
    let children: Vec<ChildSpec> = Role::all(fast)
        .into_iter()
        .map(|role| {
            let mut a = shared_args(args, &site, port);
            a.extend(["--role".into(), role.to_string()]);
            if role == Role::Plant {
                a.extend(["--problems".into(), args.problems.clone()]);
                a.extend(["--fmu".into(), fmu.display().to_string()]);
                if let Some(out) = &args.out {
                    a.extend(["--out".into(), out.display().to_string()]);
                }
            }
            if let Some((r, f)) = &faults {
                if *r == role {
                    a.extend([
                        "--fault".into(),
                        format!("{:?}@{}", f.kind, f.after_s).to_lowercase(),
                    ]);
                }
            }
            ChildSpec {
                label: role.to_string(),
                program: exe.clone(),
                args: a,
            }
        })
        .collect();
    let grace = seconds("--timeout", args.timeout)? + Duration::from_secs(15);
    let join = seconds("--join-timeout", args.join_timeout)?;
    let reports = run_local(&helics, port, &children, grace, join)?;
    for r in &reports {
        eprintln!(
            "{:>6}: {:.1} s, peak {:.0} MB",
            r.label,
            r.wall.as_secs_f64(),
            r.peak_rss_kb as f64 / 1024.0
        );
    }
    Ok(reports)
}

/// The P1 closed loop's wall time (s) and coordination rounds in a results folder.
fn loop_figures(dir: &std::path::Path) -> Result<(f64, f64, u64), FederateCliError> {
    // The one realization's folder, <dir>/seed_<seed>.
    let realization = std::fs::read_dir(dir)
        .ok()
        .and_then(|entries| {
            entries.filter_map(Result::ok).map(|e| e.path()).find(|p| {
                p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("seed_"))
            })
        })
        .unwrap_or_else(|| dir.to_path_buf());
    let path = realization.join("summary.json");
    let bad = |e: String| FederateCliError::Usage(format!("{}: {e}", path.display()));
    let read = |p: std::path::PathBuf| -> Result<serde_json::Value, FederateCliError> {
        let text = std::fs::read_to_string(&p).map_err(|e| bad(e.to_string()))?;
        serde_json::from_str(&text).map_err(|e| bad(e.to_string()))
    };
    let v = read(path.clone())?;
    let timings = read(realization.join("timings.json"))?;
    let p1 = &v["problems"]["P1"];
    let num = |x: &serde_json::Value| x.as_f64().ok_or_else(|| bad("P1 figures missing".into()));
    let wall = num(&timings["P1"]["wall_time_s"])?;
    let rounds = num(&p1["iterations"]["mean"])? * num(&p1["iterations"]["calls"])?;
    Ok((wall, rounds, p1["steps"].as_u64().unwrap_or(0)))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `--bench`: the federation's overhead against the in-process P1 on the same window.
fn bench(args: &Args, repeats: usize) -> Result<(), FederateCliError> {
    let root = args.out.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("ies-federate-bench-{}", std::process::id()))
    });
    let (t0, duration) = window(args)?;
    let site = site(args)?;
    let (mut in_walls, mut fed_walls, mut rounds, mut samples) = (Vec::new(), Vec::new(), 0.0, 0);
    let mut peaks = Vec::new();
    for rep in 0..repeats.max(1) {
        let in_dir = root.join(format!("inprocess_{rep}"));
        run::execute(&Study {
            case: Case::from_number(args.case).map_err(SiteError::from)?,
            kinds: vec![Kind::Problem(Problem::P1)],
            seeds: vec![site.seed],
            start_s: t0,
            duration_s: duration,
            fmu: run::locate_fmu(args.fmu.as_deref())?,
            out: in_dir.clone(),
            progress: ProgressMode::Hidden,
            jobs: None,
            shard: None,
            interrupt: Interrupt::new(),
            step_timeout_s: 600.0,
        })?;
        let fed_dir = root.join(format!("federated_{rep}"));
        let fed_args = Args {
            out: Some(fed_dir.clone()),
            local: true,
            bench: None,
            ..args.clone()
        };
        let reports = local(&fed_args)?;
        let (w_in, r_in, n) = loop_figures(&in_dir)?;
        let (w_fed, r_fed, _) = loop_figures(&fed_dir)?;
        if r_in != r_fed {
            return Err(FederateCliError::Usage(format!(
                "the runs differ: {r_in} rounds in-process, {r_fed} federated"
            )));
        }
        in_walls.push(w_in);
        fed_walls.push(w_fed);
        rounds = r_fed;
        samples = n;
        peaks = reports;
    }
    let (w_in, w_fed) = (median(in_walls), median(fed_walls));
    let n = samples.max(1) as f64;
    println!(
        "P1 {:.2} h from {:.2} h, {samples} samples, {rounds:.0} coordination rounds, median of {} runs:",
        duration / 3600.0,
        t0 / 3600.0,
        repeats.max(1)
    );
    println!(
        "  in-process closed loop {w_in:.2} s ({:.2} ms per sample)",
        1e3 * w_in / n
    );
    println!(
        "  federated closed loop  {w_fed:.2} s ({:.2} ms per sample)",
        1e3 * w_fed / n
    );
    println!(
        "  federation overhead    {:.2} ms per sample, {:.3} ms per coordination round",
        1e3 * (w_fed - w_in) / n,
        1e3 * (w_fed - w_in) / rounds.max(1.0)
    );
    for r in &peaks {
        println!(
            "  {:>6} peak memory {:.0} MB",
            r.label,
            r.peak_rss_kb as f64 / 1024.0
        );
    }
    println!("(results in {})", root.display());
    Ok(())
}
