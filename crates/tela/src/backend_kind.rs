//! The backends by name: one enum for the command line, the viewer and reports.

use serde::{Deserialize, Serialize};

/// Which backend runs a simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum BackendKind {
    /// The multi-threaded CPU backend (f32 or f64).
    #[default]
    Cpu,
    /// wgpu compute shaders (f32 two-float state).
    Gpu,
}

impl BackendKind {
    /// Both, CPU first.
    pub const ALL: [BackendKind; 2] = [Self::Cpu, Self::Gpu];
    /// `"cpu"` or `"gpu"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Cpu => "cpu",
            Self::Gpu => "gpu",
        }
    }
    /// The other one (what the viewer's `b` switches to).
    pub fn other(self) -> BackendKind {
        match self {
            Self::Cpu => Self::Gpu,
            Self::Gpu => Self::Cpu,
        }
    }
}

impl std::fmt::Display for BackendKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for BackendKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL.into_iter().find(|b| b.name() == s).ok_or_else(|| format!("unknown backend `{s}`: use cpu or gpu"))
    }
}
