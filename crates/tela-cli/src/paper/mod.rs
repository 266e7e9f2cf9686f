//! `tela paper`: the paper's experiments, rerun and judged by numbers.

use clap::Args;
use std::path::PathBuf;

use crate::Failure;

#[derive(Args)]
pub struct PaperArgs {
    /// Output directory for report.md, summary.json, CSVs and PNGs.
    #[arg(long)]
    pub out: PathBuf,
    /// Fewer frames and runs: a few minutes on a 2-core machine.
    #[arg(long)]
    pub quick: bool,
    /// Which solvers run the experiments.
    #[arg(long, default_value = "cpu", value_name = "cpu|gpu|both")]
    pub backend: String,
}

pub fn paper(_args: PaperArgs) -> Result<(), Failure> {
    Err(Failure::Run("tela paper is being written".into()))
}
