//! tela's animation exporters: a run recorded frame by frame into a USD ASCII
//! file (`.usda`) or a binary glTF (`.glb`), for Blender, Houdini, Omniverse
//! and other tools animators use. Both stream to disk: memory does not grow
//! with the number of frames (see [`Format`] for each layout).
//!
//! The API is a [`Recorder`]: create it for a [`Simulation`], hand it the
//! simulation after each frame you want, and finish it.
//!
//! ```no_run
//! use tela_export::{Format, Recorder};
//! let scene = tela::Scene::load("drape-table")?;
//! let mut sim = tela::Simulation::cpu(&scene, tela::Precision::F32);
//! // Every 5th frame, counted from the simulation's frame now (0 here).
//! let mut rec = Recorder::create("drape.usda", Format::Usd, &sim, 5)?;
//! rec.frame(&mut sim)?; // the starting state
//! for _ in 0..100 {
//!     sim.step_frame()?;
//!     rec.frame(&mut sim)?; // written when due, skipped otherwise
//! }
//! let summary = rec.finish()?;
//! println!("{} frames into {}", summary.frames, summary.path.display());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! [`record`] does the same in one call (what `tela run --export` and the
//! Python module's `Simulation.record` do).

#![warn(missing_docs)]

mod gltf;
mod meshes;
mod spool;
mod take;
mod usd;

use std::fmt;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use tela::{Pose, Simulation, SolverError};

use crate::gltf::{GltfWriter, MAX_GLB_BYTES, MAX_GLTF_FRAMES};
use crate::take::Take;
use crate::usd::UsdWriter;

/// An export format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// USD ASCII (`.usda`, or `.usd`): the cloth as a `Mesh` with time-sampled
    /// `points`, `normals` and `extent`; spheres, capsules and boxes as
    /// `Sphere`, `Capsule` and `Cube` (scaled) prims, a plane as a large square
    /// `Mesh`, each with time-sampled `xformOp:translate` and `xformOp:orient`.
    /// Time codes are frame numbers; `timeCodesPerSecond` and
    /// `framesPerSecond` are the simulation's frames per simulated second.
    /// Every animated attribute streams into a temporary file of its own,
    /// copied into place at the end.
    Usd,
    /// Binary glTF 2.0 (`.glb`): the cloth as one mesh with a morph target per
    /// recorded frame and a STEP `weights` animation that shows target k at
    /// frame k's time (Blender: shape keys); colliders as meshes on nodes with
    /// LINEAR translation and rotation channels. Times in simulated seconds.
    /// The binary chunk streams into temporary files, copied into the GLB at
    /// the end. Limits: 65,535 recorded frames and 4 GiB.
    Gltf,
}

impl Format {
    /// The format a file name asks for: `.usda` or `.usd`, `.glb`.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Format, ExportError> {
        let path = path.as_ref();
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("usda" | "usd") => Ok(Format::Usd),
            Some("glb") => Ok(Format::Gltf),
            _ => Err(ExportError::Input(format!(
                "cannot tell the export format of `{}`\n  fix: name the file .usda (USD) or .glb (glTF)",
                path.display()
            ))),
        }
    }

    /// The format's name on the command line: `usd` or `gltf`.
    pub fn name(self) -> &'static str {
        match self {
            Format::Usd => "usd",
            Format::Gltf => "gltf",
        }
    }

    /// Refuses a file name this format does not write.
    fn check_path(self, path: &Path) -> Result<(), ExportError> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let ok = match self {
            Format::Usd => matches!(ext.as_deref(), Some("usda" | "usd")),
            Format::Gltf => ext.as_deref() == Some("glb"),
        };
        if ok {
            return Ok(());
        }
        let want = match self {
            Format::Usd => ".usda (USD's text form)",
            Format::Gltf => ".glb (binary glTF; a .gltf would need its buffers in separate files)",
        };
        Err(ExportError::Input(format!(
            "--export {} writes {want}, and `{}` is named otherwise\n  fix: name the file with that extension",
            self.name(),
            path.display()
        )))
    }
}

impl std::str::FromStr for Format {
    type Err = ExportError;
    fn from_str(s: &str) -> Result<Format, ExportError> {
        match s.to_ascii_lowercase().as_str() {
            "usd" | "usda" => Ok(Format::Usd),
            "gltf" | "glb" => Ok(Format::Gltf),
            _ => Err(ExportError::Input(format!(
                "unknown export format `{s}`\n  fix: use usd (a .usda file) or gltf (a .glb file)"
            ))),
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What went wrong in an export.
#[derive(Debug)]
pub enum ExportError {
    /// A bad argument: a file name, an interval, frame data of the wrong size.
    Input(String),
    /// Reading or writing a file failed.
    Io {
        /// The file.
        path: PathBuf,
        /// The failure.
        source: io::Error,
    },
    /// The simulation failed while recording ([`record`]); the file holds the frames before it.
    Solver(SolverError),
}

impl fmt::Display for ExportError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            ExportError::Input(m) => f.write_str(m),
            ExportError::Io { path, source } => write!(
                f,
                "cannot write `{}`: {source}\n  fix: check that its directory is writable and the disk has room",
                path.display()
            ),
            ExportError::Solver(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ExportError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ExportError::Io { source, .. } => Some(source),
            ExportError::Solver(e) => Some(e),
            ExportError::Input(_) => None,
        }
    }
}

impl From<SolverError> for ExportError {
    fn from(e: SolverError) -> Self {
        ExportError::Solver(e)
    }
}

/// A finished export.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// The file written.
    pub path: PathBuf,
    /// Its format.
    pub format: Format,
    /// Frames recorded.
    pub frames: u64,
    /// The first and last recorded frame numbers.
    pub frame_range: (u64, u64),
    /// The file's size in bytes.
    pub bytes: u64,
}

/// Boxed: a recorder moves around (into Python objects, vectors) and each writer is hundreds of bytes.
enum Writer {
    Usd(Box<UsdWriter>),
    Gltf(Box<GltfWriter>),
}

/// Records a simulation into an animation file, frame by frame (see the crate docs).
pub struct Recorder {
    writer: Writer,
    path: PathBuf,
    format: Format,
    every: u64,
    /// The frame from which `every` counts.
    start: u64,
    points: usize,
    colliders: usize,
    first: Option<u64>,
    last: Option<u64>,
    frames: u64,
}

impl Recorder {
    /// A recorder of `sim`'s cloth and colliders into `path` (its directory is
    /// created if missing; the file appears whole at [`Recorder::finish`]).
    /// [`Recorder::frame`] writes every `every`-th frame counted from
    /// `sim`'s current frame.
    pub fn create(
        path: impl AsRef<Path>,
        format: Format,
        sim: &Simulation,
        every: u64,
    ) -> Result<Recorder, ExportError> {
        let path = path.as_ref().to_path_buf();
        format.check_path(&path)?;
        if every == 0 {
            return Err(ExportError::Input("--every 0: give a positive frame interval, e.g. --every 10".into()));
        }
        let dir = parent(&path);
        std::fs::create_dir_all(&dir).map_err(|source| ExportError::Io { path: path.clone(), source })?;
        let take = Take::of(sim);
        let (points, colliders) = (take.points(), take.colliders.len());
        let io = |source| ExportError::Io { path: path.clone(), source };
        let writer = match format {
            Format::Usd => Writer::Usd(Box::new(UsdWriter::new(take, &dir).map_err(io)?)),
            Format::Gltf => Writer::Gltf(Box::new(GltfWriter::new(take, &dir).map_err(io)?)),
        };
        Ok(Recorder {
            writer,
            path,
            format,
            every,
            start: sim.frame(),
            points,
            colliders,
            first: None,
            last: None,
            frames: 0,
        })
    }

    /// Whether frame `frame` is one that [`Recorder::frame`] writes.
    pub fn is_due(&self, frame: u64) -> bool {
        frame >= self.start && (frame - self.start) % self.every == 0
    }

    /// Writes `sim`'s current state (positions, normals, collider poses) if
    /// its frame is due; returns whether it was written. The frame just
    /// recorded is not written twice; an earlier one is an error.
    pub fn frame(&mut self, sim: &mut Simulation) -> Result<bool, ExportError> {
        let frame = sim.frame();
        if !self.is_due(frame) || self.last == Some(frame) {
            return Ok(false);
        }
        let positions = sim.positions()?;
        let poses: Vec<Pose> = sim.colliders().iter().map(|c| c.pose()).collect();
        self.write_frame(frame, &positions, &poses)?;
        Ok(true)
    }

    /// Writes one frame from raw data: the cloth's positions in m (one per
    /// point) and each collider's pose, at frame number `frame` (time
    /// `frame` x the frame's duration). Frames must increase; `every` does not apply.
    pub fn write_frame(&mut self, frame: u64, positions: &[[f64; 3]], poses: &[Pose]) -> Result<(), ExportError> {
        if positions.len() != self.points || poses.len() != self.colliders {
            return Err(ExportError::Input(format!(
                "frame {frame}: {} positions and {} collider poses given; the recorded scene has {} points and {} \
                 colliders\n  fix: record frames of the simulation the recorder was created for",
                positions.len(),
                poses.len(),
                self.points,
                self.colliders
            )));
        }
        if let Some(last) = self.last.filter(|&l| frame <= l) {
            return Err(ExportError::Input(format!(
                "frame {frame} is not after frame {last}, the last one recorded\n  fix: record frames in increasing \
                 order (a simulation reset or set back to an earlier state needs a new recorder)"
            )));
        }
        if let Some(bad) = positions.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(ExportError::Input(format!(
                "frame {frame}: point {bad} is at {:?}, not a finite position\n  fix: record frames before the run \
                 blows up",
                positions[bad]
            )));
        }
        if let Writer::Gltf(g) = &self.writer {
            if g.frames() >= MAX_GLTF_FRAMES {
                return Err(ExportError::Input(format!(
                    "a .glb holds at most {MAX_GLTF_FRAMES} frames of animation here\n  fix: record fewer frames \
                     (e.g. a larger --every)"
                )));
            }
            if g.bin_bytes() > MAX_GLB_BYTES {
                return Err(ExportError::Input(format!(
                    "`{}` has passed a GLB's 4 GiB limit at frame {frame}\n  fix: record fewer frames (e.g. a \
                     larger --every)",
                    self.path.display()
                )));
            }
        }
        let result = match &mut self.writer {
            Writer::Usd(w) => w.frame(frame, positions, poses),
            Writer::Gltf(w) => w.frame(frame, positions, poses),
        };
        result.map_err(|source| ExportError::Io { path: self.path.clone(), source })?;
        self.first.get_or_insert(frame);
        self.last = Some(frame);
        self.frames += 1;
        Ok(())
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the file (atomically: it appears whole, or not at all).
    pub fn finish(self) -> Result<Summary, ExportError> {
        let (Some(first), Some(last)) = (self.first, self.last) else {
            return Err(ExportError::Input(format!(
                "no frame was recorded for `{}`\n  fix: call `frame` at least once (e.g. on the starting state)",
                self.path.display()
            )));
        };
        let path = self.path;
        let io = |source| ExportError::Io { path: path.clone(), source };
        // Created as any new file is (0666 less the umask), not private as temporary files are.
        let mut builder = tempfile::Builder::new();
        builder.prefix(".tela-export-");
        #[cfg(unix)]
        builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
        let tmp = builder.tempfile_in(parent(&path)).map_err(io)?;
        let mut out = BufWriter::with_capacity(1 << 16, tmp);
        match self.writer {
            Writer::Usd(w) => w.finish(&mut out),
            Writer::Gltf(w) => w.finish(&mut out),
        }
        .map_err(io)?;
        out.flush().map_err(io)?;
        let tmp = out.into_inner().map_err(|e| io(e.into_error()))?;
        let bytes = tmp.as_file().metadata().map_err(io)?.len();
        tmp.persist(&path).map_err(|e| io(e.error))?;
        Ok(Summary { path, format: self.format, frames: self.frames, frame_range: (first, last), bytes })
    }
}

/// Records `frames` frames of `sim` into `path` (format from its name), every
/// `every`-th frame from the current one, the current state first. On a
/// solver failure (a blow-up) the file is still written, with the frames
/// before it, and the failure is returned.
pub fn record(sim: &mut Simulation, path: impl AsRef<Path>, frames: u64, every: u64) -> Result<Summary, ExportError> {
    let path = path.as_ref();
    let mut rec = Recorder::create(path, Format::from_path(path)?, sim, every)?;
    rec.frame(sim)?;
    let mut failed = None;
    let run = sim.run_frames(frames, |s, _| {
        rec.frame(s).map(|_| ()).map_err(|e| {
            let msg = e.to_string();
            failed = Some(e);
            SolverError::Backend(msg)
        })
    });
    if let Some(e) = failed {
        return Err(e);
    }
    let summary = rec.finish()?;
    run?;
    Ok(summary)
}

/// The directory a file goes in (`.` for a bare name).
fn parent(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}
