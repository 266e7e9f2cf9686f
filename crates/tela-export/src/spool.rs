//! Spools: append-only anonymous temporary files. An exporter streams each
//! animated attribute into its own spool as frames arrive and copies the
//! spools into the output in the order the format needs, so memory stays flat
//! however many frames are written.

use std::fs::File;
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::Path;

/// An append-only temporary file (removed by the OS when dropped).
pub(crate) struct Spool {
    file: BufWriter<File>,
    len: u64,
}

impl Spool {
    /// A new empty spool in `dir` (the output's directory: same disk, so the
    /// space it needs is where the output goes).
    pub(crate) fn new(dir: &Path, buffer: usize) -> io::Result<Spool> {
        Ok(Spool { file: BufWriter::with_capacity(buffer, tempfile::tempfile_in(dir)?), len: 0 })
    }

    /// Bytes written so far.
    pub(crate) fn len(&self) -> u64 {
        self.len
    }

    /// Appends `bytes`.
    pub(crate) fn write(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.len += bytes.len() as u64;
        self.file.write_all(bytes)
    }

    /// Appends formatted text.
    pub(crate) fn write_fmt(&mut self, args: std::fmt::Arguments) -> io::Result<()> {
        // Counted through a small adapter so that `len` stays exact.
        struct Counting<'a>(&'a mut Spool);
        impl Write for Counting<'_> {
            fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
                self.0.write(buf)?;
                Ok(buf.len())
            }
            fn flush(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        Counting(self).write_fmt(args)
    }

    /// Appends little-endian f32s.
    pub(crate) fn write_f32s(&mut self, xs: impl IntoIterator<Item = f32>) -> io::Result<()> {
        for x in xs {
            self.write(&x.to_le_bytes())?;
        }
        Ok(())
    }

    /// Appends little-endian u32s.
    pub(crate) fn write_u32s(&mut self, xs: impl IntoIterator<Item = u32>) -> io::Result<()> {
        for x in xs {
            self.write(&x.to_le_bytes())?;
        }
        Ok(())
    }

    /// Copies everything written into `out`, streaming.
    pub(crate) fn copy_into(self, out: &mut impl Write) -> io::Result<u64> {
        let mut file = self.file.into_inner().map_err(|e| e.into_error())?;
        file.seek(SeekFrom::Start(0))?;
        io::copy(&mut file, out)
    }
}
