//! `tela`: run the paper's cloth scenes, inspect them, measure them.

mod backend;
mod bench;
mod cli;
mod info;
mod interrupt;
mod paper;
mod peak;
mod render;
mod run;
mod view;

use clap::Parser;
use std::process::ExitCode;

use cli::{Cli, Command};

/// What went wrong, and which exit code says so.
pub enum Failure {
    /// Bad input: a scene, flag or value the user can fix (exit 2).
    Input(String),
    /// The run itself failed (exit 1).
    Run(String),
}

impl From<tela::SceneError> for Failure {
    fn from(e: tela::SceneError) -> Self {
        Failure::Input(e.to_string())
    }
}

impl From<tela::SolverError> for Failure {
    fn from(e: tela::SolverError) -> Self {
        Failure::Run(e.to_string())
    }
}

/// I/O failures name the file they were about.
pub fn io_failure(path: &std::path::Path, e: std::io::Error) -> Failure {
    Failure::Run(format!(
        "cannot write `{}`: {e}\n  fix: check that the directory exists and is writable",
        path.display()
    ))
}

/// Prints `value` as pretty JSON on stdout; a closed pipe (`| head`) is not an error.
pub fn print_json(value: &impl serde::Serialize) -> Result<(), Failure> {
    use std::io::Write;
    let text = serde_json::to_string_pretty(value).expect("JSON of plain data");
    match writeln!(std::io::stdout(), "{text}") {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(Failure::Run(format!("cannot write to stdout: {e}")))
        }
        _ => Ok(()),
    }
}

/// `tela gpu-info`: the adapter, backend, driver and limits, as JSON.
fn gpu_info() -> Result<(), Failure> {
    let report = tela_gpu::adapter_report().map_err(|e| Failure::Run(e.to_string()))?;
    print_json(&report)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(a) => info::info(a),
        Command::Run(a) => run::run(a),
        Command::Bench(a) => bench::bench(a),
        Command::Paper(a) => paper::paper(a),
        Command::GpuInfo => gpu_info(),
        Command::Render(a) => render::render(a),
        Command::View(a) => view::view(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Err(Failure::Run(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(1)
        }
    }
}
