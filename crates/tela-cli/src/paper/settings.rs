//! How much each experiment runs: the paper's sizes, or `--quick`'s.

use serde::Serialize;

/// Timing runs: `runs` runs of `windows` windows of `window_frames` frames each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Windows {
    pub runs: usize,
    pub windows: usize,
    pub window_frames: u64,
}

impl Windows {
    pub fn frames_per_run(&self) -> u64 {
        self.windows as u64 * self.window_frames
    }
    pub fn total_frames(&self) -> u64 {
        self.runs as u64 * self.frames_per_run()
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Settings {
    pub quick: bool,
    /// Experiment 1 (paper-static): snapshot frames; the runs go to the last.
    pub static_frames: Vec<u64>,
    /// Experiment 2 (paper-moving): snapshot frames; the runs go to the last.
    pub moving_frames: Vec<u64>,
    /// Experiment 3: both responses, and experiment 4's CPU and GPU on a real GPU.
    pub fps: Windows,
    /// Experiment 4's windows when the adapter is a CPU device (lavapipe): scaled down.
    pub gpu_on_cpu_device: Windows,
    /// Experiment 5: steps per frame swept; dt = frame time / substeps.
    pub sweep_substeps: Vec<u32>,
    /// Pixels of one picture panel (width, height).
    pub panel: (u32, u32),
}

impl Settings {
    pub fn full() -> Settings {
        Settings {
            quick: false,
            static_frames: vec![150, 500, 800],
            moving_frames: vec![200, 1300, 3100],
            fps: Windows { runs: 10, windows: 4, window_frames: 200 },
            gpu_on_cpu_device: Windows { runs: 3, windows: 2, window_frames: 10 },
            sweep_substeps: vec![400, 200, 100, 50, 40, 20, 10, 8, 6, 5, 4, 3, 2, 1],
            panel: (640, 480),
        }
    }

    pub fn quick() -> Settings {
        Settings {
            quick: true,
            static_frames: vec![150, 225, 300],
            moving_frames: vec![150, 200, 300],
            fps: Windows { runs: 3, windows: 2, window_frames: 50 },
            gpu_on_cpu_device: Windows { runs: 2, windows: 2, window_frames: 2 },
            sweep_substeps: vec![400, 40, 10, 4, 2, 1],
            panel: (480, 360),
        }
    }

    pub fn static_run_frames(&self) -> u64 {
        self.static_frames.iter().copied().max().unwrap_or(1)
    }
    pub fn moving_run_frames(&self) -> u64 {
        self.moving_frames.iter().copied().max().unwrap_or(1)
    }

    /// What differs from the paper's sizes, in words, for the report.
    pub fn describe(&self) -> Vec<String> {
        let list = |v: &[u64]| v.iter().map(|f| f.to_string()).collect::<Vec<_>>().join(", ");
        let w = |w: &Windows| format!("{} runs x {} windows of {} frames", w.runs, w.windows, w.window_frames);
        vec![
            format!("experiment 1 (paper-static): frames {} (paper: 150, 500, 800)", list(&self.static_frames)),
            format!("experiment 2 (paper-moving): frames {} (paper: 200, 1300, 3100)", list(&self.moving_frames)),
            format!("experiment 3: {} (paper: 10 runs, windows of 200 frames)", w(&self.fps)),
            format!(
                "experiment 4: as experiment 3 on a real GPU; {} on a CPU device (lavapipe)",
                w(&self.gpu_on_cpu_device)
            ),
            format!("experiment 5: {} time steps, {} frames each", self.sweep_substeps.len(), self.static_run_frames()),
            format!(
                "experiment 7: experiments 1 and 2's frames ({} and {}), three contacts each",
                self.static_run_frames(),
                self.moving_run_frames()
            ),
            format!("pictures: {} x {} pixels per panel", self.panel.0, self.panel.1),
        ]
    }
}
