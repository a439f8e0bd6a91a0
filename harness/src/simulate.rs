//! `ies simulate FMU [--start S] [--stop T] [--step H] [--input inputs.csv] [--set name=value ...]
//! [--output out.csv]`: simulates any FMI 2.0 Co-Simulation FMU the way `fmpy simulate` does
//! (the run itself is `fmi_import::simulate`, whose module docs list the rules), and writes the
//! outputs as CSV in FMPy's format (`"time","y1",...`, Python float formatting, `True`/`False`).
//!
//! Options map to FMPy's: `--start` = `--start-time`, `--stop` = `--stop-time`, `--step` =
//! `--output-interval` (the communication step), `--input` = `--input-file` (first column is
//! time), `--set a=1` = `--start-values a 1`, `--output` = `--output-file` (stdout if absent).

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use fmi_import::simulation::{python_float_repr, TimeGrid};
use fmi_import::{Fmu, InputTable, SimulationOptions, SimulationResult, Value};
use indicatif::{ProgressBar, ProgressStyle};

/// Arguments of `ies simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The FMI 2.0 Co-Simulation FMU (.fmu file).
    pub fmu: PathBuf,
    /// Start time (s); default: the FMU's DefaultExperiment, else 0.
    #[arg(long, allow_negative_numbers = true)]
    pub start: Option<f64>,
    /// Stop time (s); default: the FMU's DefaultExperiment, else start + 1.
    #[arg(long, allow_negative_numbers = true)]
    pub stop: Option<f64>,
    /// Communication step = output interval (s); default as fmpy (DefaultExperiment stepSize,
    /// doubled until at most 1000 steps, else a round value giving 500 to 1000 steps).
    #[arg(long, allow_negative_numbers = true)]
    pub step: Option<f64>,
    /// Input CSV: first column time (s), other columns named after FMU variables.
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// Start value NAME=VALUE (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Output CSV (default: standard output).
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// Turn on the FMU's debug logging (its messages go to standard error).
    #[arg(long)]
    pub debug_logging: bool,
}

/// What can go wrong in `ies simulate`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Opening or running the FMU failed.
    #[error(transparent)]
    Fmi(#[from] fmi_import::Error),
    /// Reading the input or writing the output failed.
    #[error("{path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The input CSV could not be used.
    #[error("input {}", .path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// What is wrong and where.
        #[source]
        source: InputError,
    },
    /// A `--set` argument is not `name=value`.
    #[error("--set {0:?}: expected NAME=VALUE")]
    BadSet(String),
}

/// What is wrong with an input CSV (the cause of [`Error::Input`]).
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The file could not be read as CSV.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// No header row.
    #[error("no columns")]
    NoColumns,
    /// A field that is not a number.
    #[error("line {line}: column {column:?}: {field:?} is not a number")]
    NotANumber {
        /// 1-based line of the file.
        line: u64,
        /// The column's header.
        column: String,
        /// The field as written.
        field: String,
        /// The parser's error.
        #[source]
        source: std::num::ParseFloatError,
    },
    /// A fractional value in a column of an Integer or Boolean variable.
    #[error("line {line}: column {column:?}: {value} is not a whole number ({column} is an {kind} variable)")]
    Fractional {
        /// 1-based line of the file.
        line: u64,
        /// The column's header (the variable's name).
        column: String,
        /// The value.
        value: f64,
        /// `Integer` or `Boolean`.
        kind: &'static str,
    },
    /// The columns do not make an input table (the importer's check).
    #[error(transparent)]
    Table(fmi_import::Error),
}

/// Prints the FMU's log messages (warnings and errors; everything with `--debug-logging`) on
/// standard error.
struct StderrLogger;

impl log::Log for StderrLogger {
    fn enabled(&self, metadata: &log::Metadata<'_>) -> bool {
        metadata.level() <= log::max_level()
    }
    fn log(&self, record: &log::Record<'_>) {
        if self.enabled(record.metadata()) {
            eprintln!("{}: {}", record.level(), record.args());
        }
    }
    fn flush(&self) {}
}

static LOGGER: StderrLogger = StderrLogger;

/// Runs `ies simulate`.
///
/// # Errors
/// See [`Error`].
pub fn run(args: &Args) -> Result<(), Error> {
    // Another subcommand may already have installed a logger: keep it then.
    if log::set_logger(&LOGGER).is_ok() {
        log::set_max_level(if args.debug_logging {
            log::LevelFilter::Info
        } else {
            log::LevelFilter::Warn
        });
    }
    let start_values = args
        .set
        .iter()
        .map(|s| {
            s.split_once('=')
                .filter(|(name, _)| !name.trim().is_empty())
                .map(|(name, value)| (name.trim().to_owned(), value.to_owned()))
                .ok_or_else(|| Error::BadSet(s.clone()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let input = args.input.as_deref().map(read_input).transpose()?;
    let fmu = Fmu::open(&args.fmu)?;
    let input = match (input, args.input.as_deref()) {
        (Some((table, lines)), Some(path)) => {
            check_input_types(&fmu, &table, &lines, path)?;
            Some(table)
        }
        _ => None,
    };
    let options = SimulationOptions {
        start_time: args.start,
        stop_time: args.stop,
        output_interval: args.step,
        start_values,
        input,
        debug_logging: args.debug_logging,
    };
    let grid = TimeGrid::resolve(fmu.model_description(), &options)?;
    let steps = grid.regular_steps();
    // A bar only for long runs; indicatif draws nothing when stderr is not a terminal.
    let bar = if steps >= 1000 {
        ProgressBar::new(steps)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} steps  t = {msg} s  ({eta} left)")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let result = fmi_import::simulate(&fmu, &options, &mut |t| {
        bar.set_position(((t - grid.start_time) / grid.output_interval).round() as u64);
        bar.set_message(format!("{t:.6}"));
    });
    bar.finish_and_clear();
    let result = result?;
    match &args.output {
        Some(path) => {
            let io = |source| Error::Io {
                path: path.clone(),
                source,
            };
            let file = std::fs::File::create(path).map_err(io)?;
            let mut w = BufWriter::new(file);
            write_csv(&mut w, &result).map_err(io)?;
            w.flush().map_err(io)?;
        }
        None => {
            let stdout = std::io::stdout();
            let mut w = BufWriter::new(stdout.lock());
            let io = |source| Error::Io {
                path: PathBuf::from("<stdout>"),
                source,
            };
            write_csv(&mut w, &result).map_err(io)?;
            w.flush().map_err(io)?;
        }
    }
    Ok(())
}

/// Refuses a fractional value in a column of an Integer or Boolean variable, naming its line
/// of the CSV file (`lines[row]`).
fn check_input_types(
    fmu: &Fmu,
    table: &InputTable,
    lines: &[u64],
    path: &Path,
) -> Result<(), Error> {
    match fmi_import::simulation::check_inputs(fmu.model_description(), table) {
        Err(fmi_import::Error::FractionalInput {
            name,
            kind,
            row,
            value,
            ..
        }) => Err(Error::Input {
            path: path.to_path_buf(),
            source: InputError::Fractional {
                line: lines.get(row).copied().unwrap_or(row as u64 + 2),
                column: name,
                value,
                kind,
            },
        }),
        other => other.map_err(Error::from),
    }
}

/// Reads an input CSV: a header row, the first column time (s), the others numeric (booleans
/// as 0/1), as `fmpy.util.read_csv` reads it. Also returns the line of each row.
fn read_input(path: &Path) -> Result<(InputTable, Vec<u64>), Error> {
    let err = |source: InputError| Error::Input {
        path: path.to_path_buf(),
        source,
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| err(e.into()))?;
    let headers: Vec<String> = reader
        .headers()
        .map_err(|e| err(e.into()))?
        .iter()
        .map(str::to_owned)
        .collect();
    if headers.is_empty() {
        return Err(err(InputError::NoColumns));
    }
    let mut time = Vec::new();
    let mut lines = Vec::new();
    let mut columns = vec![Vec::new(); headers.len() - 1];
    for (row, record) in reader.records().enumerate() {
        let record = record.map_err(|e| err(e.into()))?;
        let line = record
            .position()
            .map_or(row as u64 + 2, csv::Position::line);
        lines.push(line);
        for (j, field) in record.iter().enumerate() {
            let v: f64 = field.parse().map_err(|source| {
                err(InputError::NotANumber {
                    line,
                    column: headers[j].clone(),
                    field: field.to_owned(),
                    source,
                })
            })?;
            if j == 0 {
                time.push(v);
            } else {
                columns[j - 1].push(v);
            }
        }
    }
    let table = InputTable::new(time, headers[1..].to_vec(), columns)
        .map_err(|e| err(InputError::Table(e)))?;
    Ok((table, lines))
}

/// Writes the result as `fmpy.util.write_csv` does.
fn write_csv(w: &mut impl Write, result: &SimulationResult) -> std::io::Result<()> {
    write!(w, "\"time\"")?;
    for name in &result.names {
        write!(w, ",\"{name}\"")?;
    }
    writeln!(w)?;
    for (t, row) in result.time.iter().zip(&result.rows) {
        write!(w, "{}", python_float_repr(*t))?;
        for v in row {
            match v {
                Value::Real(x) => write!(w, ",{}", python_float_repr(*x))?,
                Value::Integer(i) => write!(w, ",{i}")?,
                Value::Boolean(b) => write!(w, ",{}", if *b { "True" } else { "False" })?,
                Value::String(s) => write!(w, ",{s}")?,
            }
        }
        writeln!(w)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_is_written_like_fmpy() {
        let result = SimulationResult {
            names: vec!["x".into(), "n".into(), "on".into()],
            time: vec![0.0, 0.1],
            rows: vec![
                vec![Value::Real(1.0), Value::Integer(0), Value::Boolean(true)],
                vec![Value::Real(1e-5), Value::Integer(3), Value::Boolean(false)],
            ],
        };
        let mut out = Vec::new();
        write_csv(&mut out, &result).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "\"time\",\"x\",\"n\",\"on\"\n0.0,1.0,0,True\n0.1,1e-05,3,False\n"
        );
    }

    #[test]
    fn input_csv_is_read_with_time_first() {
        let path =
            std::env::temp_dir().join(format!("ies-simulate-input-{}.csv", std::process::id()));
        std::fs::write(&path, "\"time\",\"u\",\"on\"\n0,1.5,1\n1, 2.5 ,0\n").unwrap();
        let (table, lines) = read_input(&path).unwrap();
        assert_eq!(lines, vec![2, 3]);
        assert_eq!(table.time, vec![0.0, 1.0]);
        assert_eq!(table.names, vec!["u", "on"]);
        assert_eq!(table.columns, vec![vec![1.5, 2.5], vec![1.0, 0.0]]);
        std::fs::write(&path, "time,u\n0,abc\n").unwrap();
        assert!(
            matches!(read_input(&path), Err(Error::Input { source: InputError::NotANumber { line: 2, column, .. }, .. }) if column == "u")
        );
        std::fs::write(&path, "time,u\n1,0\n0,1\n").unwrap();
        assert!(
            matches!(read_input(&path), Err(Error::Input { source: InputError::Table(e), .. }) if e.to_string().contains("decrease"))
        );
        std::fs::remove_file(&path).unwrap();
    }
}
