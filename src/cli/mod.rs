//! The command line (clap derive). Each command is a thin layer over the library.
//!
//! Exit codes: 0 success; 1 a check failed (`verify`); 2 bad input or usage.

/// Print to stdout like `print!`, but a write error is returned (`?`), never a panic: a closed
/// pipe ends the program quietly (exit 0), a full disk is a one-line error (exit 2).
macro_rules! out {
    ($($t:tt)*) => { $crate::cli::write_stdout(format_args!($($t)*))? };
}

/// `out!` with a newline.
macro_rules! outln {
    () => { $crate::cli::write_stdout(format_args!("\n"))? };
    ($($t:tt)*) => { $crate::cli::write_stdout(format_args!("{}\n", format_args!($($t)*)))? };
}

/// Progress and notes on stderr; a stderr that cannot be written is ignored (never a panic).
macro_rules! note {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

mod analyze;
mod bench;
mod dem;
mod ensemble;
mod frames;
mod generate;
mod jam;
mod reproduce;
mod rigidity;
mod ring;
mod serve;
mod verify;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

pub use hyperstat::scene::{EMBEDDED as DEFAULT_SCENE, EMBEDDED_NAME as DEFAULT_SCENE_NAME};

#[derive(Parser)]
#[command(
    name = "hyperstat",
    version,
    about = "Exact and numerical analysis of 2D packings of rigid frictional disks"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Read a packing, build its contact network and print (or write) the report.
    Analyze(analyze::Args),
    /// Run every theorem check on packings; exit 1 when one fails.
    Verify(verify::Args),
    /// Teach the single-loop theorems on a ring of G grains (odd vs even).
    Loop(ring::Args),
    /// Speed against accuracy of every solver, and the scenes where each one breaks.
    Bench(bench::Args),
    /// Settle a packing with the DEM (one stage) and write it with its contact forces.
    Settle(dem::SettleArgs),
    /// The μ ladder of one stiffness preset: one packing per stage, a summary CSV, resumable.
    Sweep(dem::SweepArgs),
    /// Compress disks in a periodic cell to a target pressure (no gravity) and write the packing.
    Jam(jam::JamArgs),
    /// A μ ladder (at a pressure) or a pressure ladder (at a μ) of jammed periodic packings, resumable.
    JamSweep(jam::JamSweepArgs),
    /// Run the seed's protocol and write its seven figures, their data and a claims table.
    Reproduce(reproduce::Args),
    /// Sample the force networks a contact network admits (uniformly, several chains).
    Ensemble(ensemble::Args),
    /// Rigid clusters, floppy modes and over-constrained contacts, by pebble game and exactly.
    Rigidity(rigidity::Args),
    /// Make a rolling-deposition packing of N disks (the fixtures' and benchmarks' scene).
    Generate(generate::Args),
    /// The lesson on odd and even loops on a local web server (pages and a JSON API).
    Serve(serve::Args),
    /// The lesson's pages as static files with their data computed ahead (works offline).
    Lesson(serve::LessonArgs),
}

/// A clap parser for one of the library's named enums (its names listed in `--help`).
pub fn named<T>(names: &'static [&'static str]) -> impl clap::builder::TypedValueParser<Value = T>
where
    T: serde::de::DeserializeOwned + Clone + Send + Sync + 'static,
{
    use clap::builder::TypedValueParser as _;
    // Every listed name parses (tested in `hyperstat::names`).
    clap::builder::PossibleValuesParser::new(names)
        .map(|s| hyperstat::names::from_name::<T>(&s).expect("a listed name parses"))
}

/// Parse the command line, run the command, map errors to exit code 2.
pub fn run() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // A flag's bad value is one line naming the flag, as the library's errors are
            // (clap's first line: "invalid value '99999' for '--port <PORT>': …").
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::InvalidValue | ErrorKind::ValueValidation
            ) {
                let text = e.render().to_string();
                let line = text.lines().next().unwrap_or_default();
                note!("hyperstat: error: {}", line.trim_start_matches("error: "));
                return ExitCode::from(2);
            }
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let result = match cli.command {
        Command::Analyze(a) => analyze::run(a),
        Command::Verify(a) => verify::run(a),
        Command::Loop(a) => ring::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Settle(a) => dem::run_settle(a),
        Command::Sweep(a) => dem::run_sweep(a),
        Command::Jam(a) => jam::run(a),
        Command::JamSweep(a) => jam::run_sweep(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Ensemble(a) => ensemble::run(a),
        Command::Generate(a) => generate::run(a),
        Command::Rigidity(a) => rigidity::run(a),
        Command::Serve(a) => serve::run(a),
        Command::Lesson(a) => serve::run_lesson(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            // A closed pipe (`| head`) is not an error.
            if e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) {
                return ExitCode::SUCCESS;
            }
            // The library's errors already name their cause; other errors print their chain.
            if e.downcast_ref::<hyperstat::Error>().is_some() {
                note!("hyperstat: error: {e}");
            } else {
                note!("hyperstat: error: {e:#}");
            }
            ExitCode::from(2)
        }
    }
}

/// Write formatted text to stdout (see `out!`).
pub fn write_stdout(args: std::fmt::Arguments) -> anyhow::Result<()> {
    use std::io::Write as _;
    let mut o = std::io::stdout().lock();
    o.write_fmt(args)
        .and_then(|_| o.flush())
        .map_err(|source| hyperstat::Error::Write {
            file: "stdout".into(),
            source,
        })?;
    Ok(())
}

/// Write text to a path, or to stdout for `-`.
pub fn emit(path: &std::path::Path, text: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    if path.as_os_str() == "-" {
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes())?;
        out.write_all(b"\n")?;
        out.flush()?;
    } else {
        std::fs::write(path, format!("{text}\n")).map_err(|source| hyperstat::Error::Write {
            file: path.display().to_string(),
            source,
        })?;
    }
    Ok(())
}
