//! `ies serve`: the IES as a BOPTEST test case over HTTP ([`harness::testcase`] on the
//! [`serve`] server), or with `--bench`, the server's throughput and overhead measured by a
//! trivial client on 127.0.0.1 ([`crate::serve_bench`]).

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use harness::testcase::IesFactory;
use serve::{Limits, Server};

/// Errors of `ies serve`.
#[derive(Debug, thiserror::Error)]
pub enum ServeCmdError {
    /// The FMU cannot be found or opened.
    #[error("{0}")]
    Setup(String),
    /// The server failed.
    #[error(transparent)]
    Serve(#[from] serve::ServeError),
    /// The benchmark failed.
    #[error("bench: {0}")]
    Bench(String),
}

/// Arguments of `ies serve`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Address to listen on (port 0: any free port; the address is printed).
    #[arg(long, default_value = "127.0.0.1:8000")]
    pub addr: String,
    /// The plant FMU (default: $IES_FMU, else <target>/fmu/ies.fmu, built if missing).
    #[arg(long)]
    pub fmu: Option<PathBuf>,
    /// Sessions idle this many seconds (at least 1) are stopped.
    #[arg(
        long,
        default_value_t = 900,
        allow_negative_numbers = true,
        value_parser = harness::count_arg::at_least::<u64>(1),
    )]
    pub idle_timeout: u64,
    /// Sessions at most at once (at least 1).
    #[arg(
        long,
        default_value_t = 16,
        allow_negative_numbers = true,
        value_parser = harness::count_arg::at_least::<usize>(1),
    )]
    pub max_sessions: usize,
    /// Measure instead of serving: steps per second of one session and of --bench-sessions
    /// concurrent ones (5 s steps, a trivial client on 127.0.0.1), and the server's overhead
    /// per step beside the FMU step.
    #[arg(long)]
    pub bench: bool,
    /// Steps per session of the benchmark.
    #[arg(
        long,
        default_value_t = 720,
        allow_negative_numbers = true,
        value_parser = harness::count_arg::at_least::<u64>(1),
    )]
    pub bench_steps: u64,
    /// Concurrent sessions of the benchmark's second part.
    #[arg(
        long,
        default_value_t = 4,
        allow_negative_numbers = true,
        value_parser = harness::count_arg::at_least::<usize>(1),
    )]
    pub bench_sessions: usize,
}

/// `ies serve`.
pub fn run(args: &Args) -> Result<(), ServeCmdError> {
    let fmu = harness::run::locate_fmu(args.fmu.as_deref())
        .map_err(|e| ServeCmdError::Setup(e.to_string()))?;
    let factory = Arc::new(IesFactory::new(&fmu).map_err(|e| ServeCmdError::Setup(e.to_string()))?);
    let limits = Limits {
        idle: Duration::from_secs(args.idle_timeout),
        max_sessions: args.max_sessions.max(args.bench_sessions),
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| ServeCmdError::Setup(format!("tokio runtime: {e}")))?;
    runtime.block_on(async {
        let addr = if args.bench {
            "127.0.0.1:0"
        } else {
            &args.addr
        };
        let server = Server::start(addr, factory, limits).await?;
        if args.bench {
            let base = format!("http://{}", server.addr());
            let (steps, sessions) = (args.bench_steps, args.bench_sessions);
            // The client blocks: it runs beside the server's tasks on this worker thread.
            let report = tokio::task::block_in_place(|| {
                crate::serve_bench::measure(&base, server.stats(), steps, sessions)
            })
            .map_err(ServeCmdError::Bench)?;
            println!("{report}");
            server.shutdown().await?;
            return Ok(());
        }
        println!(
            "ies serve: test case \"ies\" listening on http://{} (OpenAPI at /openapi.json)",
            server.addr()
        );
        let _ = std::io::stdout().flush();
        server.wait().await?;
        Ok(())
    })
}
