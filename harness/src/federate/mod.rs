//! `ies federate`: the closed-loop study of `ies run` with the plant and every agent of the
//! controller as HELICS federates ([`federation`]): P1's slow EMPC and fast agents, or a
//! supervisory baseline's (P2 to P4) upper layer and lower trackers.
//!
//! - `--role plant|slow|fast1|fast2|fast3|upper|lower1|... --broker HOST[:PORT]`: one federate.
//!   The plant federate is `ies run`'s master with the controller behind a HELICS proxy
//!   ([`federation::plant::RemoteController`]) and writes `ies run`'s results folder.
//! - `--local`: a broker on 127.0.0.1 in this process and every federate as a child process of
//!   this executable; with several controllers in `--problems`, one federation per controller
//!   after the other around one plant process, which writes `ies run`'s study of them all.
//!
//! - `--sites N` ([`sites`]): N sites under one grid instruction, split by an aggregator
//!   federate (`--role aggregator`; a site's federates take `--site I`).
//! - `--bench` and `--bench-sites` ([`bench`]): the federation's overhead and the cost of a site.
//!
//! Every federate takes the same run arguments (`--case`, `--seed`, `--hours`, `--start-hour`):
//! each builds the day-ahead plan and the decomposition itself, deterministically.

pub mod bench;
mod local;
pub mod sites;

use std::path::PathBuf;
use std::time::Duration;

use controllers::closed_loop::{ControlError, Controller};
use controllers::problems::{Problem, Setup};
use federation::agents::{rounds, run_agent, FederateError, Run};
use federation::clock::{Clock, ClockError};
use federation::fault::{BadFault, Fault};
use federation::helics::{FederateConfig, Helics, HelicsError};
use federation::launch::LaunchError;
use federation::plant::RemoteController;
use federation::role::{Role, UnknownRole};
use federation::site::{Site, SiteError};
use scenario::{Case, Scenario};

use crate::count_arg::at_least;
use crate::interrupt::Interrupt;
use crate::progress::ProgressMode;
use crate::run::{self, Kind, Study, StudyError, STEP_S};
use crate::window::WindowArgs;

/// Default port of HELICS's zmq broker.
pub const DEFAULT_PORT: u16 = 23405;

/// Arguments of `ies federate`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Run one federate: plant, slow, fast1, fast2 or fast3 (P1), upper, lower1, lower2, ...
    /// (P2 to P4; as many trackers as the configuration has subsystems), of site `--site`, or
    /// aggregator.
    #[arg(long, conflicts_with = "local")]
    pub role: Option<String>,
    /// Many sites under one grid operator: N sites (real-time curves from N seeds drawn from
    /// --seed) and an aggregator that splits the grid's instruction among them.
    #[arg(long, allow_negative_numbers = true, value_parser = at_least::<usize>(1))]
    pub sites: Option<usize>,
    /// With --role and --sites: the site (0-based) this federate belongs to.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = at_least::<usize>(0))]
    pub site: usize,
    /// The day-ahead plan computed once for the federation (`federation::plan` bytes; `--local`
    /// writes it and passes it to every federate). Without it each federate plans the day.
    #[arg(long)]
    pub plan: Option<PathBuf>,
    /// Plans the day once for a federation across machines: writes the plan to this file (for
    /// every federate's --plan) and prints the federation's roles, one a line, the plant first.
    #[arg(long, conflicts_with_all = ["role", "local", "plan"])]
    pub write_plan: Option<PathBuf>,
    /// The broker, HOST[:PORT] (HELICS zmq; default port 23405).
    #[arg(long, default_value = "127.0.0.1")]
    pub broker: String,
    /// This machine's address as the broker reaches it (default: 127.0.0.1 for a broker on
    /// 127.0.0.1, else every interface).
    #[arg(long)]
    pub interface: Option<String>,
    /// This federate's own port (HELICS's --localport), where the broker reaches its core: open
    /// it on a firewalled machine. The plant of several controllers joins the i-th federation
    /// on PORT + i. Default: the broker hands one out (from its --portstart).
    #[arg(long, conflicts_with = "local", allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(1024..))]
    pub local_port: Option<u16>,
    /// A broker on 127.0.0.1 and every federate as its own process, on this machine.
    #[arg(long)]
    pub local: bool,
    /// With --local: the ports of the federation, PORT and PORT + 1 the broker's, the next
    /// ones (two per federate) its federates'; with several controllers the next federation's
    /// follow. Refused when one is in use or in the ephemeral range. Default: a free block of
    /// its own outside the ephemeral range, apart from every other federation of this
    /// machine.
    #[arg(long, requires = "local", allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(1024..))]
    pub port_start: Option<u16>,
    /// The paper's case: 1 (25 % capacity) or 2 (no grid response).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = at_least::<u32>(1))]
    pub case: u32,
    /// The federated controller: P1 (the DEMPC) or a supervisory baseline, P2, P3 or P4 (one
    /// per federation; --sites runs P1).
    #[arg(long, default_value = "P1")]
    pub problems: String,
    /// Seed of the real-time curves (default: the scenario's own seed).
    #[arg(long, allow_negative_numbers = true, value_parser = at_least::<u64>(0))]
    pub seed: Option<u64>,
    /// Output folder of the plant federate (default: results/case<N>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The simulated window.
    #[command(flatten)]
    pub window: WindowArgs,
    /// The plant FMU (default: as `ies run` finds it).
    #[arg(long)]
    pub fmu: Option<PathBuf>,
    /// Timeout of every HELICS wait inside the run, s: a dead or hanging federate is reported
    /// after it.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub timeout: f64,
    /// Timeout of joining the federation, s (every federate builds its set-up first).
    #[arg(long, default_value_t = 600.0, allow_negative_numbers = true)]
    pub join_timeout: f64,
    /// Benchmark: REPEATS times the window in-process (`ies run --problems P1`) and federated
    /// (`--local`), side by side; prints the closed loops' wall time per sample and the
    /// federation's overhead per sample and per coordination round, and each federate's peak
    /// memory.
    #[arg(long, conflicts_with = "role", allow_negative_numbers = true, value_parser = at_least::<usize>(1))]
    pub bench: Option<usize>,
    /// Benchmark of the cost of a site: `--local --sites N` for each N of the list (e.g.
    /// 1,2,4,8,16) over --hours; prints wall time per simulated hour and the peak memory of
    /// the whole process tree.
    #[arg(long, conflicts_with_all = ["role", "bench"])]
    pub bench_sites: Option<String>,
    /// A fault to commit, for tests: KIND@SECONDS with --role; with --local ROLE:KIND@SECONDS
    /// (the role of site 0, or of the only site) or siteI_ROLE:KIND@SECONDS (site I of
    /// --sites) (KIND: die, hang, garbage, late; seconds after the run's start).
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
    /// Writing results.
    #[error(transparent)]
    Out(#[from] crate::outdir::OutError),
}

/// `ies federate` from the command line. A federate that fails reports its error and leaves
/// at once ([`federation::helics::exit_now`]): a HELICS call of it may still be pending (one
/// that timed out, or one the failure interrupted), and HELICS's own exit-time clean-up would
/// wait for it for ever.
pub fn main(args: &Args) -> Result<(), FederateCliError> {
    let result = dispatch(args);
    if let Err(e) = &result {
        if args.role.is_some() || federation::helics::left_pending() {
            eprintln!("error: {}", crate::run::error_chain(e));
            federation::helics::exit_now(1);
        }
    }
    result
}

fn dispatch(args: &Args) -> Result<(), FederateCliError> {
    if let Some(repeats) = args.bench {
        return bench::overhead(args, repeats);
    }
    if let Some(list) = &args.bench_sites {
        return bench::sites(args, list);
    }
    if args.local {
        local::local(args)?;
        return Ok(());
    }
    if let Some(path) = &args.write_plan {
        return prepare(args, path);
    }
    let Some(role) = &args.role else {
        return Err(FederateCliError::Usage(
            "give --role plant|slow|fast1|fast2|fast3|upper|lower1|... (one federate) or --local"
                .into(),
        ));
    };
    let role: Role = role.parse()?;
    let fault = args.fault.as_deref().map(str::parse::<Fault>).transpose()?;
    let helics = Helics::load()?;
    let site = site(args)?;
    let (t0, duration) = window(args)?;
    let problems = federated_problems(args)?;
    if role == Role::Plant && args.sites.is_none() {
        return plant(args, &helics, site, &problems, (t0, duration));
    }
    let problem = one_problem(args, &problems)?;
    let connect = connect(args)?;
    let clock = Clock::new(t0, duration, STEP_S, rounds(problem))?;
    let plan = args.plan.as_deref().map(read_plan).transpose()?;
    match (role, args.sites) {
        (Role::Aggregator, None) => Err(FederateCliError::Usage(
            "the aggregator needs --sites N".into(),
        )),
        (Role::Aggregator, Some(n)) => sites::aggregator(
            &helics,
            fleet(args, n)?,
            base_seed(args)?,
            clock,
            connect,
            &sites::fleet_out(args.out.as_deref(), args.case, n),
        ),
        (Role::Plant, Some(n)) => {
            only_p1_with_sites(problem)?;
            sites::site_plant(
                &helics,
                &site,
                plan.as_ref(),
                &connect,
                clock,
                &run::locate_fmu(args.fmu.as_deref())?,
                &sites::fleet_out(args.out.as_deref(), args.case, n),
            )
        }
        _ => {
            let run = Run {
                site,
                t0,
                duration,
                step: STEP_S,
                connect,
                fault,
                plan,
                problem,
            };
            run_agent(&helics, role, &run, ready)?;
            Ok(())
        }
    }
}

/// Tells `--local`'s launcher that this federate's set-up is built.
fn ready() {
    ready_for("");
}

/// Tells `--local`'s launcher that the plant of several controllers' federations is about to
/// join the federation `stage` (the controller's name; empty: its only one).
fn ready_for(stage: &str) {
    use std::io::Write;
    let mut out = std::io::stdout();
    let _ = if stage.is_empty() {
        writeln!(out, "{}", federation::launch::READY)
    } else {
        writeln!(out, "{} {stage}", federation::launch::READY)
    };
    let _ = out.flush();
}

/// The seed of the run (of the grid's signal with --sites; site 0's curves).
fn base_seed(args: &Args) -> Result<u64, FederateCliError> {
    Ok(match args.seed {
        Some(s) => s,
        None => {
            Scenario::default_day()
                .map_err(SiteError::from)?
                .generator
                .seed
        }
    })
}

/// The sites of `--sites n`: site i's real-time curves from the i-th seed drawn from the
/// base seed (as `ies run --seeds n` draws them; site 0 has the base seed).
fn fleet(args: &Args, n: usize) -> Result<Vec<Site>, FederateCliError> {
    if n == 0 {
        return Err(FederateCliError::Usage("--sites must be at least 1".into()));
    }
    let sites: Vec<Site> = run::draw_seeds(base_seed(args)?, n)
        .into_iter()
        .enumerate()
        .map(|(index, seed)| Site {
            index,
            case: args.case,
            seed,
        })
        .collect();
    sites[0].capacity()?;
    Ok(sites)
}

/// Reads a plan written by [`write_plan`].
fn read_plan(path: &std::path::Path) -> Result<schedule::Schedule, FederateCliError> {
    let bytes = std::fs::read(path)
        .map_err(|e| FederateCliError::Usage(format!("--plan {}: {e}", path.display())))?;
    federation::plan::decode(&bytes)
        .map_err(|e| FederateCliError::Usage(format!("--plan {}: {e}", path.display())))
}

/// Plans the day once for a local federation and writes it to a file of its own (removed by
/// the caller); returns the file and the plan.
fn write_plan(site: &Site) -> Result<(PathBuf, schedule::Schedule), FederateCliError> {
    let plan = site.plan()?;
    let path = std::env::temp_dir().join(format!("ies-federate-plan-{}.bin", std::process::id()));
    crate::outdir::write_atomic(&path, &federation::plan::encode(&plan))?;
    Ok((path, plan))
}

/// `--write-plan FILE`: the day-ahead plan for every federate of a federation across machines,
/// and its roles on stdout.
fn prepare(args: &Args, path: &std::path::Path) -> Result<(), FederateCliError> {
    window(args)?;
    let problem = federated_problem(args)?;
    let site = site(args)?;
    let plan = site.plan()?;
    let roles = federation::agents::roles(problem, &site.setup(Some(&plan))?)?;
    crate::outdir::write_atomic(path, &federation::plan::encode(&plan))?;
    for r in roles {
        println!("{r}");
    }
    Ok(())
}

/// This federate's site.
fn site(args: &Args) -> Result<Site, FederateCliError> {
    let n = args.sites.unwrap_or(1);
    if args.site >= n {
        return Err(FederateCliError::Usage(format!(
            "--site {} with {n} site(s)",
            args.site
        )));
    }
    Ok(fleet(args, n)?.swap_remove(args.site))
}

/// The controllers of `--problems`, each run by a federation of its own (P1, P2, P3, P4).
fn federated_problems(args: &Args) -> Result<Vec<Problem>, FederateCliError> {
    run::parse_kinds(&args.problems)?
        .into_iter()
        .map(|k| match k {
            Kind::Problem(p @ (Problem::P1 | Problem::P2 | Problem::P3 | Problem::P4)) => Ok(p),
            other => Err(FederateCliError::Usage(format!(
                "--problems {}: {other:?} does not run as federates (P1, P2, P3, P4 do)",
                args.problems
            ))),
        })
        .collect()
}

/// The one controller of an agent's (or an aggregator's, or a benchmark's) federation.
fn one_problem(args: &Args, problems: &[Problem]) -> Result<Problem, FederateCliError> {
    match problems {
        [p] => Ok(*p),
        _ => Err(FederateCliError::Usage(format!(
            "--problems {}: only the plant federate (and --local) takes several controllers; \
             an agent belongs to the federation of one",
            args.problems
        ))),
    }
}

/// The one controller of `--problems` that the federation runs.
fn federated_problem(args: &Args) -> Result<Problem, FederateCliError> {
    one_problem(args, &federated_problems(args)?)
}

/// Many sites run the DEMPC (P1).
fn only_p1_with_sites(problem: Problem) -> Result<(), FederateCliError> {
    if problem != Problem::P1 {
        return Err(FederateCliError::Usage(format!(
            "--sites runs P1's DEMPC at every site, not {}",
            problem.name()
        )));
    }
    Ok(())
}

fn window(args: &Args) -> Result<(f64, f64), FederateCliError> {
    args.window.seconds().map_err(FederateCliError::Usage)
}

fn seconds(what: &str, s: f64) -> Result<Duration, FederateCliError> {
    Duration::try_from_secs_f64(s)
        .ok()
        .filter(|d| !d.is_zero())
        .ok_or_else(|| FederateCliError::Usage(format!("{what} {s} s must be positive")))
}

/// The zmq core's options for `--broker`, `--interface` and `--local-port`.
fn connect(args: &Args) -> Result<FederateConfig, FederateCliError> {
    connect_to(args, &args.broker, 0)
}

/// The zmq core's options for the broker `broker` (HOST[:PORT]), `--interface` and the
/// `federation`-th port from `--local-port`.
fn connect_to(
    args: &Args,
    broker: &str,
    federation: usize,
) -> Result<FederateConfig, FederateCliError> {
    let (host, port) = match broker.rsplit_once(':') {
        Some((h, p)) => (
            h.to_string(),
            p.parse::<u16>()
                .map_err(|_| FederateCliError::Usage(format!("--broker {broker}: bad port")))?,
        ),
        None => (broker.to_string(), DEFAULT_PORT),
    };
    let interface = args.interface.clone().unwrap_or_else(|| {
        if host == "127.0.0.1" || host == "localhost" {
            "127.0.0.1".into()
        } else {
            "*".into()
        }
    });
    let local_port = match args.local_port {
        Some(p) => {
            let q = u32::from(p) + federation as u32;
            let q = u16::try_from(q).map_err(|_| {
                FederateCliError::Usage(format!(
                    "--local-port {p}: federation {} would take port {q}",
                    federation + 1
                ))
            })?;
            format!(" --localport={q}")
        }
        None => String::new(),
    };
    Ok(FederateConfig {
        core_type: "zmq".into(),
        core_init: format!(
            "--broker_address=tcp://{host} --brokerport={port} --localinterface={interface}{local_port} --loglevel=error"
        ),
        timeout: seconds("--timeout", args.timeout)?,
        join_timeout: seconds("--join-timeout", args.join_timeout)?,
    })
}

/// The plant federate: `ies run`'s study of `problems`, one run after the other, each
/// controller behind a HELICS proxy joining that controller's federation (`--broker` has one
/// broker per controller, comma-separated, in the order of `--problems`).
fn plant(
    args: &Args,
    helics: &Helics,
    site: Site,
    problems: &[Problem],
    (t0, duration): (f64, f64),
) -> Result<(), FederateCliError> {
    let brokers: Vec<&str> = args.broker.split(',').map(str::trim).collect();
    if brokers.len() != problems.len() {
        return Err(FederateCliError::Usage(format!(
            "--broker {}: one broker per controller of --problems {} ({}), comma-separated",
            args.broker,
            args.problems,
            problems.len()
        )));
    }
    let links = problems
        .iter()
        .zip(&brokers)
        .enumerate()
        .map(|(i, (&p, b))| {
            Ok((
                p,
                connect_to(args, b, i)?,
                Clock::new(t0, duration, STEP_S, rounds(p))?,
            ))
        })
        .collect::<Result<Vec<_>, FederateCliError>>()?;
    let case = Case::from_number(args.case).map_err(SiteError::from)?;
    let study = Study {
        case,
        kinds: problems.iter().map(|&p| Kind::Problem(p)).collect(),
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
        preview: scenario::Preview::Forecast,
        scenario: scenario::DEFAULT_SCENARIO.into(),
        qp_path: None,
    };
    let helics = helics.clone();
    let several = problems.len() > 1;
    let factory = move |kind: Kind, _: &Setup| -> Result<Box<dyn Controller>, ControlError> {
        let link = links.iter().find(|(p, _, _)| kind == Kind::Problem(*p));
        let Some((problem, connect, clock)) = link else {
            return Err(ControlError::Failed {
                controller: format!("{kind:?}"),
                message: "not a controller of this federation".into(),
            });
        };
        if several {
            ready_for(problem.name());
        } else {
            ready();
        }
        RemoteController::connect(&helics, *problem, &site, *clock, connect)
            .map(|c| Box::new(c) as Box<dyn Controller>)
            .map_err(|e| ControlError::Failed {
                controller: format!("{} (federated)", problem.name()),
                message: e.to_string(),
            })
    };
    let out = run::execute_with(&study, &factory)?;
    println!("{}", out.out.join("tables.md").display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        args: Args,
    }

    fn parse(argv: &[&str]) -> Args {
        use clap::Parser;
        Cli::try_parse_from(std::iter::once("federate").chain(argv.iter().copied()))
            .unwrap()
            .args
    }

    #[test]
    fn the_federates_port_and_the_federations_ports_are_validated() {
        use clap::Parser;
        let c = connect(&parse(&["--role", "upper", "--local-port", "23411"])).unwrap();
        assert!(c.core_init.contains("--localport=23411"), "{}", c.core_init);
        let args = parse(&["--role", "plant", "--local-port", "23410"]);
        let second = connect_to(&args, "10.0.0.1:23407", 1).unwrap();
        assert!(
            second.core_init.contains("--localport=23411"),
            "{}",
            second.core_init
        );
        assert!(!connect(&parse(&[]))
            .unwrap()
            .core_init
            .contains("localport"));
        for argv in [
            &["--role", "upper", "--local-port", "80"][..],
            &["--role", "upper", "--local-port", "70000"][..],
            &["--role", "upper", "--local-port", "-1"][..],
            &["--port-start", "24000"][..],
            &["--local", "--port-start", "1000"][..],
            &["--local", "--local-port", "24000"][..],
        ] {
            let cli = Cli::try_parse_from(std::iter::once("federate").chain(argv.iter().copied()));
            assert!(cli.is_err(), "{argv:?} accepted");
        }
        assert_eq!(
            parse(&["--local", "--port-start", "24000"]).port_start,
            Some(24000)
        );
    }

    #[test]
    fn the_window_and_the_timeouts_are_refused_out_of_range() {
        // The window's ranges are window.rs's; here, that federate passes them through.
        let e = window(&parse(&["--start-hour", "23.5", "--hours", "1"])).unwrap_err();
        assert!(e.to_string().contains("must stay within the day"), "{e}");
        assert_eq!(
            window(&parse(&["--start-hour", "13", "--hours", "0.5"])).unwrap(),
            (46800.0, 1800.0)
        );
        for (argv, says) in [
            (&["--timeout", "-3"][..], "--timeout -3 s must be positive"),
            (
                &["--join-timeout", "0"][..],
                "--join-timeout 0 s must be positive",
            ),
        ] {
            let e = connect(&parse(argv)).unwrap_err().to_string();
            assert!(e.contains(says), "{argv:?}: {e}");
        }
    }
}
