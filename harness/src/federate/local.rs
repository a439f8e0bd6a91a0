//! `ies federate --local`: a broker on 127.0.0.1 and every federate of the study as a process
//! of its own (the plant, the DEMPC's agents or a baseline's layers, per site), with the
//! arguments they share and the faults a test asks one of them to commit.

use std::time::Duration;

use federation::fault::Fault;
use federation::helics::Helics;
use federation::launch::{run_local, run_staged, ChildSpec, LocalRun, Stage};
use federation::ports::{ports_for, PortBlock};
use federation::role::Role;

use super::{
    base_seed, connect, federated_problems, fleet, one_problem, only_p1_with_sites, seconds, site,
    sites, window, write_plan, Args, FederateCliError,
};
use crate::run;

/// The arguments every federate of a local run shares.
fn shared_args(args: &Args, seed: u64, broker: &str, problems: &str) -> Vec<String> {
    let mut a: Vec<String> = vec![
        "federate".into(),
        "--broker".into(),
        broker.into(),
        "--case".into(),
        args.case.to_string(),
        "--seed".into(),
        seed.to_string(),
        "--hours".into(),
        args.window.hours.to_string(),
        "--start-hour".into(),
        args.window.start_hour.to_string(),
        "--timeout".into(),
        args.timeout.to_string(),
        "--join-timeout".into(),
        args.join_timeout.to_string(),
        "--problems".into(),
        problems.into(),
    ];
    if let Some(n) = args.sites {
        a.extend(["--sites".into(), n.to_string()]);
    }
    a
}

/// A fault of `--local --fault`: which federate commits it, and what.
#[derive(Debug, Clone, PartialEq)]
struct LocalFault {
    site: usize,
    role: Role,
    fault: Fault,
}

/// `ROLE:KIND@SECONDS` (site 0) or `siteI_ROLE:KIND@SECONDS`, for a federation of `sites`.
fn local_fault(f: &str, sites: usize) -> Result<LocalFault, FederateCliError> {
    let usage = || {
        FederateCliError::Usage(format!(
            "--fault {f}: expected ROLE:KIND@SECONDS or siteI_ROLE:KIND@SECONDS"
        ))
    };
    let (who, fault) = f.split_once(':').ok_or_else(usage)?;
    let (site, role) = match who.strip_prefix("site") {
        Some(rest) => {
            let (i, role) = rest.split_once('_').ok_or_else(usage)?;
            (i.parse::<usize>().map_err(|_| usage())?, role)
        }
        None => (0, who),
    };
    if site >= sites {
        return Err(FederateCliError::Usage(format!(
            "--fault {f}: site {site} does not exist (sites 0 to {})",
            sites - 1
        )));
    }
    Ok(LocalFault {
        site,
        role: role.parse()?,
        fault: fault.parse()?,
    })
}

/// `--local`: a broker and every federate (of every site, and the aggregator with --sites) as
/// child processes; with several controllers in --problems, one federation per controller
/// after the other around one plant process, which writes `ies run`'s study of them all.
pub(super) fn local(args: &Args) -> Result<LocalRun, FederateCliError> {
    let seed = base_seed(args)?;
    let n = args.sites.unwrap_or(1);
    fleet(args, n)?;
    window(args)?;
    connect(args)?;
    let problems = federated_problems(args)?;
    if args.sites.is_some() {
        only_p1_with_sites(one_problem(args, &problems)?)?;
    }
    let faults = args
        .fault
        .as_deref()
        .map(|f| local_fault(f, n))
        .transpose()?;
    let helics = Helics::load()?;
    let exe = std::env::current_exe()
        .map_err(|e| FederateCliError::Usage(format!("the path of this executable: {e}")))?;
    let fmu = run::locate_fmu(args.fmu.as_deref())?;
    let fleet_out = args
        .sites
        .map(|n| sites::fleet_out(args.out.as_deref(), args.case, n));
    let out = fleet_out.clone().or_else(|| args.out.clone());
    if let Some(dir) = &fleet_out {
        crate::outdir::claim(dir, false)?;
    }
    // The day-ahead plan once for every federate (the single site's plant plans inside
    // `ies run`'s own study).
    let first = site(args)?;
    let (plan, schedule) = write_plan(&first)?;
    let roles = first
        .setup(Some(&schedule))
        .map_err(FederateCliError::from)
        .and_then(|setup| {
            problems
                .iter()
                .map(|&p| Ok(federation::agents::roles(p, &setup)?))
                .collect::<Result<Vec<_>, FederateCliError>>()
        });
    // Each federation's ports: its broker and its federates (the aggregator and every site's
    // with --sites), apart from every other federation of this machine.
    let blocks = roles.and_then(|roles| {
        let federates: Vec<usize> = roles
            .iter()
            .map(|r| r.len() * n + usize::from(args.sites.is_some()))
            .collect();
        Ok((roles, port_blocks(args.port_start, &federates)?))
    });
    let (roles, blocks) = match blocks {
        Ok(r) => r,
        Err(e) => {
            let _ = std::fs::remove_file(&plan);
            return Err(e);
        }
    };
    let brokers: Vec<String> = blocks
        .iter()
        .map(|b| format!("127.0.0.1:{}", b.broker_port()))
        .collect();
    let several = problems.len() > 1;
    // One federate's process: `role` of site `i` in the federation of `controllers` at
    // `broker`.
    let child = |role: Role, i: usize, controllers: &str, broker: &str| -> ChildSpec {
        let mut a = shared_args(args, seed, broker, controllers);
        a.extend(["--role".into(), role.to_string()]);
        if args.sites.is_some() {
            a.extend(["--site".into(), i.to_string()]);
        }
        if role != Role::Aggregator {
            a.extend(["--plan".into(), plan.display().to_string()]);
        }
        if role == Role::Plant {
            a.extend(["--fmu".into(), fmu.display().to_string()]);
        }
        if matches!(role, Role::Plant | Role::Aggregator) {
            if let Some(out) = &out {
                a.extend(["--out".into(), out.display().to_string()]);
            }
        }
        if let Some(LocalFault {
            site,
            role: r,
            fault: f,
        }) = &faults
        {
            if *r == role && *site == i {
                a.extend([
                    "--fault".into(),
                    format!("{:?}@{}", f.kind, f.after_s).to_lowercase(),
                ]);
            }
        }
        let label = if args.sites.is_some() {
            format!("site{i}_{role}")
        } else if several && role != Role::Plant {
            format!("{controllers} {role}")
        } else {
            role.to_string()
        };
        ChildSpec {
            label,
            program: exe.clone(),
            args: a,
        }
    };
    let grace = seconds("--timeout", args.timeout)? + Duration::from_secs(15);
    let join = seconds("--join-timeout", args.join_timeout)?;
    let run = if several {
        // The plant joins each controller's federation in turn; each federation's broker and
        // agents start when the plant says it is about to join it.
        let lead = child(Role::Plant, 0, &args.problems, &brokers.join(","));
        let stages: Vec<Stage> = problems
            .iter()
            .zip(&roles)
            .zip(blocks.into_iter().zip(&brokers))
            .map(|((p, roles), (ports, broker))| Stage {
                name: p.name().to_string(),
                ports,
                children: roles
                    .iter()
                    .filter(|&&r| r != Role::Plant)
                    .map(|&r| child(r, 0, p.name(), broker))
                    .collect(),
            })
            .collect();
        run_staged(&helics, &lead, &stages, grace, join)
    } else {
        let mut children: Vec<ChildSpec> = Vec::new();
        if args.sites.is_some() {
            children.push(child(Role::Aggregator, 0, &args.problems, &brokers[0]));
        }
        for i in 0..n {
            for &role in &roles[0] {
                children.push(child(role, i, &args.problems, &brokers[0]));
            }
        }
        let ports = blocks
            .into_iter()
            .next()
            .ok_or_else(|| FederateCliError::Usage("no federation to run".into()))?;
        run_local(&helics, ports, &children, grace, join)
    };
    let _ = std::fs::remove_file(&plan);
    let run = run?;
    if args.sites.is_none() || n <= 2 {
        for r in &run.children {
            eprintln!(
                "{:>14}: {:.1} s, peak {:.0} MB",
                r.label,
                r.wall.as_secs_f64(),
                r.peak_rss_kb as f64 / 1024.0
            );
        }
    }
    eprintln!(
        "{} federates: {:.1} s, peak memory of the process tree {:.0} MB",
        run.children.len(),
        run.wall.as_secs_f64(),
        run.peak_tree_rss_kb as f64 / 1024.0
    );
    Ok(run)
}

/// The ports of each federation of a local run (`federates[s]` federates in federation s): from
/// `--port-start P` one block after the other (P, P + 1 the first broker's, its federates' next,
/// then the second federation's), else free blocks chosen anywhere outside the ephemeral range.
fn port_blocks(
    start: Option<u16>,
    federates: &[usize],
) -> Result<Vec<PortBlock>, FederateCliError> {
    let mut blocks: Vec<PortBlock> = Vec::with_capacity(federates.len());
    for &f in federates {
        let block = match start {
            Some(p) => {
                let at = blocks
                    .last()
                    .map_or(u32::from(p), |b| u32::from(*b.range().end()) + 1);
                let at = u16::try_from(at).map_err(|_| {
                    FederateCliError::Usage(format!(
                        "--port-start {p}: the federations' ports run past 65535"
                    ))
                })?;
                PortBlock::at(at, ports_for(f))
            }
            None => PortBlock::reserve(ports_for(f)),
        };
        blocks.push(block.map_err(|e| {
            let given = start.map_or(String::new(), |p| format!("--port-start {p}: "));
            FederateCliError::Usage(format!("{given}{e}"))
        })?);
    }
    Ok(blocks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_local_fault_names_its_site_or_site_0() {
        let f = local_fault("fast2:late@30", 1).unwrap();
        assert_eq!((f.site, f.role), (0, Role::Fast(1)));
        assert_eq!(f.fault, "late@30".parse().unwrap());
        let f = local_fault("site3_plant:die@5", 4).unwrap();
        assert_eq!((f.site, f.role), (3, Role::Plant));
        assert_eq!(f.fault, "die@5".parse().unwrap());
    }

    #[test]
    fn a_local_fault_outside_the_fleet_or_malformed_is_refused() {
        for (f, sites, says) in [
            ("site2_fast1:hang@10", 2, "site 2 does not exist"),
            ("site_fast1:hang@10", 2, "expected ROLE:KIND@SECONDS"),
            ("sitex_fast1:hang@10", 2, "expected ROLE:KIND@SECONDS"),
            ("fast1hang@10", 1, "expected ROLE:KIND@SECONDS"),
        ] {
            let e = local_fault(f, sites).unwrap_err().to_string();
            assert!(e.contains(says), "{f}: {e}");
        }
        assert!(local_fault("site0_boss:die@1", 1).is_err());
    }
}
