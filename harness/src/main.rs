//! `ies`: the command line of the integrated energy system project.
//!
//! Each subcommand lives in its own module; this file only parses arguments and reports errors
//! readably (the error and each of its causes once, no backtrace) with a non-zero exit status;
//! a closed stdout ends it quietly with status 0 ([`pipe`]). The subcommands that load a
//! third-party FMU end without running exit handlers ([`end_after_foreign_code`]).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod decompose;
mod model;
mod pipe;
mod schedule;
mod serve_bench;
mod serve_cmd;
mod simulate;

/// Distributed economic MPC of a grid-connected integrated energy system.
#[derive(Debug, Parser)]
#[command(name = "ies", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Report the plant model: nominal point, time constants and Jacobians.
    Model(model::Args),
    /// The vertical-horizontal decomposition of the paper's section 3 (graph, time scales,
    /// Algorithm 1, subsystems, both orders compared).
    Decompose(decompose::Args),
    /// The day-ahead plan of the paper's section 4 (baseline, unit modes, storage references)
    /// for a case, with its hourly inputs and the MILP's figures.
    Schedule(schedule::Args),
    /// Simulate any FMI 2.0 Co-Simulation FMU like `fmpy simulate` (outputs as CSV).
    Simulate(simulate::Args),
    /// The paper's closed-loop study through the FMU: P1..P4 (or the plan open loop) on one
    /// case, with KPIs, tables and figures.
    Run(harness::run::Args),
    /// Joins the folders of a study's shards (`ies run --shard K/N`) into the study one
    /// process would have written.
    Merge(harness::shard::MergeArgs),
    /// Benchmarks: our MPC solves against CasADi + IPOPT on the same NLPs, FMU throughput,
    /// closed-loop wall times, peak memory.
    Bench(harness::bench::Args),
    /// The IES as a BOPTEST test case over HTTP (BOPTEST's API, sessions, KPIs, results page).
    Serve(serve_cmd::Args),
    /// The plant and every DEMPC agent as HELICS federates (one per process; --local runs
    /// them all on this machine with a broker on 127.0.0.1).
    Federate(harness::federate::Args),
}

fn main() -> ExitCode {
    pipe::quiet_broken_pipe_panics();
    let cli = Cli::parse();
    let foreign_fmu = match &cli.command {
        Command::Simulate(_) => true,
        Command::Decompose(args) => args.fmu.is_some(),
        _ => false,
    };
    let code = report(run(cli.command));
    // A step that never returned is still running inside its FMU, which keeps that FMU loaded
    // and extracted: its folder is removed here (for a foreign FMU the destructors removed it
    // already), and the FMU's code must not see the exit handlers run under it.
    if foreign_fmu || fmi_import::abandoned_instances() > 0 {
        fmi_import::remove_extraction_folders();
        end_after_foreign_code(code);
    }
    ExitCode::from(code)
}

/// Ends the process with `code` without running the exit handlers of the libraries still
/// loaded. For subcommands that loaded an FMU that is not ours: its instances are freed and its
/// extraction folder removed by then (the importer's destructors ran when the subcommand
/// returned), but a library marked NODELETE (any binary with a GNU unique symbol, as C++ code
/// using the standard library often has) stays mapped, and its static destructors and
/// `fini` functions would still run at `exit`. Some FMUs' do not survive that: pythonfmu's
/// `finalizePythonInterpreter` reads an object its own static destructor already freed and
/// ends an otherwise complete run with "free(): corrupted unsorted chunks" (SIGABRT). After
/// `fmi2FreeInstance`, none of the FMU's code has any business running.
fn end_after_foreign_code(code: u8) -> ! {
    use std::io::Write;
    // `_exit` flushes nothing: the outputs are flushed here, and a failure to flush stdout is
    // reported in the status (a broken pipe is not a failure, as everywhere in `ies`).
    let flushed = match std::io::stdout().flush() {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            eprintln!("error: writing to standard output\n  caused by: {e}");
            false
        }
        _ => true,
    };
    let _ = std::io::stderr().flush();
    let code = if flushed { code } else { 1 };
    // SAFETY: `_exit` takes a plain integer and does not return; nothing of this process is
    // needed after it (outputs flushed above, temporary folders removed by destructors).
    unsafe { libc::_exit(i32::from(code)) }
}

fn run(command: Command) -> Result<(), Box<dyn std::error::Error>> {
    let result: Result<(), Box<dyn std::error::Error>> = match command {
        Command::Model(args) => model::run(&args).map_err(Into::into),
        Command::Simulate(args) => simulate::run(&args).map_err(Into::into),
        Command::Decompose(args) => decompose::run(&args).map_err(Into::into),
        Command::Schedule(args) => schedule::run(&args).map_err(Into::into),
        Command::Run(args) => harness::run::main(&args).map_err(Into::into),
        Command::Merge(args) => harness::shard::main(&args).map_err(Into::into),
        Command::Bench(args) => harness::bench::run(&args).map_err(Into::into),
        Command::Serve(args) => serve_cmd::run(&args).map_err(Into::into),
        Command::Federate(args) => harness::federate::main(&args).map_err(Into::into),
    };
    result
}

/// The exit status of a subcommand's result, with the error and each of its causes printed.
fn report(result: Result<(), Box<dyn std::error::Error>>) -> u8 {
    match result {
        Ok(()) => 0,
        // stdout closed early (`ies ... | head`): not a failure.
        Err(err) if pipe::is_broken_pipe(err.as_ref()) => 0,
        Err(err) => {
            // Each cause once: one whose text is already printed (an error that shows its
            // source in its own message) is not repeated.
            let mut printed = err.to_string();
            eprintln!("error: {printed}");
            let mut source = err.source();
            while let Some(cause) = source {
                let text = cause.to_string();
                if !printed.contains(&text) {
                    eprintln!("  caused by: {text}");
                    printed.push('\n');
                    printed.push_str(&text);
                }
                source = cause.source();
            }
            1
        }
    }
}
