//! Checkpoints: a simulation's whole state on disk, to resume a run bit for bit.
//!
//! A [`Checkpoint`] holds the resolved scene (as TOML), the solver settings it
//! ran with, the full [`State`] (every point's high and low parts, Verlet's
//! kept acceleration, each collider's pose and motion state, frames and steps),
//! the simulated time, and a record of the caller's own (`tela run` keeps its
//! options and running figures there). A checkpoint from another format or tela
//! version, a truncated one and one that fails its checksum are refused with a
//! [`CheckpointError`], never read into a wrong state.
//!
//! The file, little-endian:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `TELACKPT` |
//! | 4 | format version, [`CHECKPOINT_FORMAT`] |
//! | 8 | header length `h` |
//! | `h` | header, JSON: tela version, scene TOML, settings, frame, steps, counts, the caller's record |
//! | 8 | simulated time in s (`steps * dt`) |
//! | 16 x 8 per collider | pose translation, rotation `[x, y, z, w]`, lerp target, lerp other end, user offset |
//! | 3 x 8 per point, per array | `pos_hi`, `pos_lo`, `vel_hi`, `vel_lo`, then `verlet_accel` if the header says so |
//! | 8 | FNV-1a 64 of every byte before |
//!
//! Every float is stored as its IEEE 754 bits, so it comes back exactly; the
//! header holds none (JSON numbers need not parse back to the same bits).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::backend_kind::BackendKind;
use crate::colliders::{ColliderState, Pose};
use crate::scene::{Integrator, Scene};
use crate::simulation::{PointState, Precision, State};

/// The layout version written and the only one read.
pub const CHECKPOINT_FORMAT: u32 = 1;

/// The file name `tela run` gives its checkpoint inside the run's directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.tela";

const MAGIC: &[u8; 8] = b"TELACKPT";
/// Magic, format version, header length.
const PREAMBLE: usize = 8 + 4 + 8;
const COLLIDER_F64S: usize = 16;

/// FNV-1a 64: a hash fixed by its definition, the same on every machine.
fn fnv1a64(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h = (h ^ b as u64).wrapping_mul(0x100_0000_01b3);
    }
    h
}
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

impl State {
    /// FNV-1a 64 of the exact bits of every position and velocity: the
    /// little-endian bytes of each `f64` of `pos_hi`, `pos_lo`, `vel_hi` and
    /// `vel_lo`, in that order, point by point, x y z. Two states have the same
    /// digest when (short of a collision) they hold the same bits.
    pub fn digest(&self) -> u64 {
        let p = &self.points;
        [&p.pos_hi, &p.pos_lo, &p.vel_hi, &p.vel_lo]
            .into_iter()
            .flatten()
            .flatten()
            .fold(FNV_OFFSET, |h, x| fnv1a64(h, &x.to_bits().to_le_bytes()))
    }
}

/// The solver settings a checkpoint was written with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointSettings {
    /// The backend that ran it.
    pub backend: BackendKind,
    /// Its float type.
    pub precision: Precision,
    /// The integrator (also the scene's `solver.integrator`).
    pub integrator: Integrator,
    /// Worker threads asked for (0: the default). Any count gives the same bits.
    pub threads: usize,
}

/// A simulation's whole state with what it needs to go on (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// The resolved scene (every command-line override applied).
    pub scene: Scene,
    /// The solver settings.
    pub settings: CheckpointSettings,
    /// The state, exactly.
    pub state: State,
    /// The caller's own record, kept as it is. Integers and strings come back
    /// exactly; keep a float that must come back exactly as its bits
    /// ([`f64::to_bits`]).
    pub record: serde_json::Value,
}

/// Why a checkpoint cannot be read or written; each names the file and a fix.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("cannot {action} checkpoint `{}`: {message}\n  fix: check the path and its permissions", path.display())]
    /// The file cannot be read or written.
    Io {
        /// `read` or `write`.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    #[error("`{origin}` is not a tela checkpoint (it does not start with `TELACKPT`)\n  fix: give the run directory whose checkpoint.tela `tela run` wrote")]
    /// The bytes do not start with the magic.
    NotACheckpoint {
        /// The file.
        origin: String,
    },
    #[error("checkpoint `{origin}` was written by {found}; this is tela {} (format {CHECKPOINT_FORMAT}), which cannot continue it bit for bit\n  fix: resume it with the tela that wrote it, or start the run again", env!("CARGO_PKG_VERSION"))]
    /// Written by another tela version or in another format.
    Version {
        /// The file.
        origin: String,
        /// What wrote it, in words.
        found: String,
    },
    #[error("checkpoint `{origin}` is truncated: it has {have} bytes and needs {need}\n  fix: the write was cut short or the file was copied in part; use a complete copy, or start the run again")]
    /// Shorter than its header says.
    Truncated {
        /// The file.
        origin: String,
        /// Bytes present.
        have: u64,
        /// Bytes needed.
        need: u64,
    },
    #[error("checkpoint `{origin}` is corrupt: {why}\n  fix: the file was damaged after it was written; use an intact copy, or start the run again")]
    /// Damaged: a failed checksum, or contents that do not fit together.
    Corrupt {
        /// The file.
        origin: String,
        /// What is wrong.
        why: String,
    },
}

/// The header, JSON (no floats).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    tela_version: String,
    scene: String,
    settings: CheckpointSettings,
    frame: u64,
    steps: u64,
    points: u64,
    colliders: u64,
    verlet_accel: bool,
    record: serde_json::Value,
}

/// A writer that hashes what passes through it.
struct Hashing<W> {
    inner: W,
    hash: u64,
}

impl<W: Write> Hashing<W> {
    fn put(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.hash = fnv1a64(self.hash, bytes);
        self.inner.write_all(bytes)
    }
    fn put_f64s(&mut self, xs: impl IntoIterator<Item = f64>) -> std::io::Result<()> {
        for x in xs {
            self.put(&x.to_bits().to_le_bytes())?;
        }
        Ok(())
    }
}

fn collider_f64s(c: &ColliderState) -> impl Iterator<Item = f64> {
    let p = c.pose;
    p.translation.into_iter().chain(p.rotation).chain(c.lerp_target).chain(c.lerp_other).chain(c.user_offset)
}

/// Reads from a slice whose length was checked beforehand.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn f64(&mut self) -> f64 {
        let b: [u8; 8] = self.bytes[self.at..self.at + 8].try_into().expect("8 bytes");
        self.at += 8;
        f64::from_bits(u64::from_le_bytes(b))
    }
    fn v3(&mut self) -> [f64; 3] {
        [self.f64(), self.f64(), self.f64()]
    }
    fn rows(&mut self, n: usize) -> Vec<[f64; 3]> {
        (0..n).map(|_| self.v3()).collect()
    }
}

impl Checkpoint {
    /// Writes the checkpoint in the format of the module docs.
    pub fn write_to(&self, w: impl Write) -> std::io::Result<()> {
        let p = &self.state.points;
        let header = Header {
            tela_version: env!("CARGO_PKG_VERSION").to_string(),
            scene: self.scene.to_toml(),
            settings: self.settings,
            frame: self.state.frame,
            steps: self.state.steps,
            points: p.len() as u64,
            colliders: self.state.colliders.len() as u64,
            verlet_accel: p.verlet_accel.is_some(),
            record: self.record.clone(),
        };
        let json = serde_json::to_vec(&header).map_err(std::io::Error::other)?;
        let mut h = Hashing { inner: w, hash: FNV_OFFSET };
        h.put(MAGIC)?;
        h.put(&CHECKPOINT_FORMAT.to_le_bytes())?;
        h.put(&(json.len() as u64).to_le_bytes())?;
        h.put(&json)?;
        h.put_f64s([self.time_s()])?;
        for c in &self.state.colliders {
            h.put_f64s(collider_f64s(c))?;
        }
        for rows in [&p.pos_hi, &p.pos_lo, &p.vel_hi, &p.vel_lo].into_iter().chain(&p.verlet_accel) {
            h.put_f64s(rows.iter().flatten().copied())?;
        }
        let sum = h.hash;
        h.inner.write_all(&sum.to_le_bytes())?;
        h.inner.flush()
    }

    /// The checkpoint as bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::new();
        self.write_to(&mut out).expect("writing to memory");
        out
    }

    /// Simulated time in s, as the simulation computes it (`steps * dt`).
    pub fn time_s(&self) -> f64 {
        self.state.steps as f64 * self.scene.step_s()
    }

    /// Writes the checkpoint to `path` atomically: to a temporary file beside
    /// it, flushed to the disk (fsync), then renamed over `path`. A crash or
    /// a kill at any moment leaves either the old checkpoint or the new one.
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        let io = |e: std::io::Error| CheckpointError::Io {
            action: "write",
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let mut name = path.file_name().unwrap_or_default().to_os_string();
        name.push(".tmp");
        let tmp = path.with_file_name(name);
        let written = (|| {
            let mut w = BufWriter::new(File::create(&tmp)?);
            self.write_to(&mut w)?;
            let file = w.into_inner().map_err(|e| e.into_error())?;
            file.sync_all()?;
            drop(file);
            std::fs::rename(&tmp, path)
        })();
        if let Err(e) = written {
            let _ = std::fs::remove_file(&tmp);
            return Err(io(e));
        }
        // The rename is durable once the directory is on disk too (best effort:
        // not every platform opens directories).
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            let _ = File::open(dir).and_then(|d| d.sync_all());
        }
        Ok(())
    }

    /// Reads and checks the checkpoint at `path`.
    pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
        let bytes = std::fs::read(path).map_err(|e| CheckpointError::Io {
            action: "read",
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }

    /// Parses and checks a checkpoint; `origin` names it in errors. Every
    /// length is checked before it is used: any input gives a checkpoint or an
    /// error, never a panic or an allocation larger than the input.
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Checkpoint, CheckpointError> {
        let origin = origin.to_string();
        let have = bytes.len() as u64;
        let corrupt = |why: String| CheckpointError::Corrupt { origin: origin.clone(), why };
        if bytes[..bytes.len().min(MAGIC.len())] != MAGIC[..bytes.len().min(MAGIC.len())] || bytes.is_empty() {
            return Err(CheckpointError::NotACheckpoint { origin });
        }
        if bytes.len() < PREAMBLE {
            return Err(CheckpointError::Truncated { origin, have, need: PREAMBLE as u64 + 16 });
        }
        let format = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if format != CHECKPOINT_FORMAT {
            return Err(CheckpointError::Version { origin, found: format!("checkpoint format {format}") });
        }
        let header_len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
        // The header, the time and the checksum at least.
        let min_len = header_len.checked_add(PREAMBLE as u64 + 16);
        if min_len.is_none_or(|n| have < n) {
            return Err(CheckpointError::Truncated { origin, have, need: min_len.unwrap_or(u64::MAX) });
        }
        let body = &bytes[..bytes.len() - 8];
        let stored_sum = u64::from_le_bytes(bytes[bytes.len() - 8..].try_into().expect("8 bytes"));
        let sum_ok = fnv1a64(FNV_OFFSET, body) == stored_sum;
        let header_end = PREAMBLE + header_len as usize;
        let header: Header = match serde_json::from_slice(&bytes[PREAMBLE..header_end]) {
            Ok(h) => h,
            Err(e) if sum_ok => return Err(corrupt(format!("its header is not what this tela writes: {e}"))),
            Err(_) => return Err(corrupt("the checksum does not match its contents".into())),
        };
        let arrays = 4 + u64::from(header.verlet_accel);
        let need = header
            .colliders
            .checked_mul(8 * COLLIDER_F64S as u64)
            .zip(header.points.checked_mul(24 * arrays))
            .and_then(|(c, p)| c.checked_add(p))
            .and_then(|n| n.checked_add(min_len.expect("checked above")));
        match need {
            Some(n) if have < n => return Err(CheckpointError::Truncated { origin, have, need: n }),
            None => return Err(CheckpointError::Truncated { origin, have, need: u64::MAX }),
            Some(n) if have > n => return Err(corrupt(format!("it has {} bytes after its end", have - n))),
            _ => {}
        }
        if !sum_ok {
            return Err(corrupt("the checksum does not match its contents".into()));
        }
        // The same format from another tela version: the layout fits, the numbers may not.
        if header.tela_version != env!("CARGO_PKG_VERSION") {
            return Err(CheckpointError::Version { origin, found: format!("tela {}", header.tela_version) });
        }
        let scene = Scene::parse(&header.scene, &format!("{origin} (its scene)"), "checkpoint")
            .map_err(|e| corrupt(format!("its scene is not valid: {e}")))?;
        let (points, colliders) = (header.points as usize, header.colliders as usize);
        let s = header.settings;
        let expect = [
            (points == scene.points(), format!("it holds {points} points and its scene has {}", scene.points())),
            (
                colliders == scene.resolved_colliders().len(),
                format!("it holds {colliders} colliders and its scene has {}", scene.resolved_colliders().len()),
            ),
            (
                s.integrator == scene.solver.integrator,
                format!("its settings say {} and its scene {}", s.integrator.name(), scene.solver.integrator.name()),
            ),
            (
                Some(header.steps) == header.frame.checked_mul(scene.substeps() as u64),
                format!("{} steps do not make {} frames of {} steps", header.steps, header.frame, scene.substeps()),
            ),
            (
                !header.verlet_accel || s.integrator == Integrator::Verlet,
                format!("it keeps Verlet's acceleration for {}", s.integrator.name()),
            ),
            (
                s.backend == BackendKind::Cpu || s.precision == Precision::F32,
                "it says the GPU ran in f64, which it cannot".to_string(),
            ),
        ];
        if let Some((_, why)) = expect.into_iter().find(|(ok, _)| !ok) {
            return Err(corrupt(why));
        }
        let mut c = Cursor { bytes, at: header_end };
        let time_s = c.f64();
        let state_colliders = (0..colliders)
            .map(|_| {
                let translation = c.v3();
                let rotation = [c.f64(), c.f64(), c.f64(), c.f64()];
                ColliderState {
                    pose: Pose { translation, rotation },
                    lerp_target: c.v3(),
                    lerp_other: c.v3(),
                    user_offset: c.v3(),
                }
            })
            .collect();
        let points = PointState {
            pos_hi: c.rows(points),
            pos_lo: c.rows(points),
            vel_hi: c.rows(points),
            vel_lo: c.rows(points),
            verlet_accel: header.verlet_accel.then(|| c.rows(points)),
        };
        let state = State { frame: header.frame, steps: header.steps, points, colliders: state_colliders };
        let ck = Checkpoint { scene, settings: s, state, record: header.record };
        if ck.time_s().to_bits() != time_s.to_bits() {
            return Err(corrupt(format!("its time {time_s} s is not {} steps of its time step", ck.state.steps)));
        }
        Ok(ck)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::Simulation;

    fn checkpoint(integrator: Integrator, frames: u64) -> Checkpoint {
        let mut scene = Scene::load("paper-moving").expect("preset");
        scene.cloth.nx = 6;
        scene.cloth.ny = 5;
        scene.solver.substeps = 10;
        scene.solver.integrator = integrator;
        let mut sim = Simulation::cpu(&scene, Precision::F32);
        for _ in 0..frames {
            sim.step_frame().expect("frame");
        }
        Checkpoint {
            settings: CheckpointSettings {
                backend: BackendKind::Cpu,
                precision: Precision::F32,
                integrator,
                threads: 0,
            },
            state: sim.state().expect("state"),
            scene,
            record: serde_json::json!({ "note": "test", "n": u64::MAX }),
        }
    }

    #[test]
    fn round_trips_exactly() {
        for integrator in Integrator::ALL {
            let ck = checkpoint(integrator, 3);
            let back = Checkpoint::from_bytes(&ck.to_bytes(), "t").expect("reads back");
            assert_eq!(back, ck, "{}", integrator.name());
            assert_eq!(back.state.digest(), ck.state.digest());
        }
    }

    #[test]
    fn every_truncation_and_every_flipped_byte_is_refused() {
        let bytes = checkpoint(Integrator::Verlet, 2).to_bytes();
        for n in 0..bytes.len() {
            let e = Checkpoint::from_bytes(&bytes[..n], "t").expect_err("a prefix is refused");
            let expected = if n == 0 {
                matches!(e, CheckpointError::NotACheckpoint { .. })
            } else {
                matches!(e, CheckpointError::Truncated { .. })
            };
            assert!(expected, "prefix of {n} bytes: {e}");
        }
        for k in 0..bytes.len() {
            let mut b = bytes.clone();
            b[k] ^= 0x10;
            assert!(Checkpoint::from_bytes(&b, "t").is_err(), "byte {k} flipped was accepted");
        }
    }

    #[test]
    fn another_version_is_refused_by_name() {
        let mut bytes = checkpoint(Integrator::Rk4, 1).to_bytes();
        bytes[8] = 9;
        let e = Checkpoint::from_bytes(&bytes, "old.tela").expect_err("another format");
        assert!(e.to_string().contains("format 9") && e.to_string().contains("fix"), "{e}");
        // Another tela version, with a valid checksum.
        let ck = checkpoint(Integrator::Rk4, 1);
        let text = String::from_utf8_lossy(&ck.to_bytes()).into_owned();
        let ours = format!("\"tela_version\":\"{}\"", env!("CARGO_PKG_VERSION"));
        assert!(text.contains(&ours));
        let mut bytes = ck.to_bytes();
        let at = bytes.windows(ours.len()).position(|w| w == ours.as_bytes()).expect("version in header");
        let v = at + ours.len() - 2; // the version's last character
        bytes[v] = if bytes[v] == b'9' { b'8' } else { b'9' };
        let n = bytes.len() - 8;
        let sum = fnv1a64(FNV_OFFSET, &bytes[..n]);
        bytes[n..].copy_from_slice(&sum.to_le_bytes());
        let e = Checkpoint::from_bytes(&bytes, "other.tela").expect_err("another version");
        assert!(matches!(e, CheckpointError::Version { .. }) && e.to_string().contains("tela 0."), "{e}");
    }

    #[test]
    fn digest_is_fnv1a_of_the_bits() {
        // FNV-1a 64 of no bytes is its offset basis; of b"a" a published value.
        assert_eq!(fnv1a64(FNV_OFFSET, b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(FNV_OFFSET, b"a"), 0xaf63_dc4c_8601_ec8c);
        let mut ck = checkpoint(Integrator::Rk4, 2);
        let d = ck.state.digest();
        ck.state.points.vel_lo[3][1] = f64::from_bits(ck.state.points.vel_lo[3][1].to_bits() ^ 1);
        assert_ne!(ck.state.digest(), d, "one bit of one low part changes the digest");
    }

    #[test]
    fn write_replaces_atomically() {
        let dir = std::env::temp_dir().join(format!("tela-ckpt-unit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join(CHECKPOINT_FILE);
        let a = checkpoint(Integrator::Rk4, 1);
        a.write(&path).expect("write");
        let b = checkpoint(Integrator::Rk4, 2);
        b.write(&path).expect("write again");
        assert_eq!(Checkpoint::read(&path).expect("read"), b);
        assert!(!dir.join("checkpoint.tela.tmp").exists(), "no temporary left");
        let e = Checkpoint::read(&dir.join("missing.tela")).expect_err("missing");
        assert!(matches!(e, CheckpointError::Io { .. }), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
