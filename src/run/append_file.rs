//! An append-only file for the MCAP writer: refuses to overwrite, never seeks back.
//!
//! The MCAP writer runs with `disable_seeking`, so each chunk is assembled in memory and
//! appended whole; this type enforces that (any seek other than to the current end fails)
//! and makes `flush` reach the disk (`fdatasync`), so that a closed chunk survives a power
//! cut, not only a killed process.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Write buffer in front of the file: one `write(2)` per 256 KiB.
const BUFFER_BYTES: usize = 256 * 1024;

#[derive(Debug)]
pub struct AppendFile {
    file: BufWriter<File>,
    position: u64,
    /// Bytes handed to the OS, shared with the status view.
    written: Arc<AtomicU64>,
    sync: bool,
}

impl AppendFile {
    /// Creates `path`; fails with `AlreadyExists` when it exists (a run is never overwritten).
    pub fn create_new(path: &Path, sync: bool, written: Arc<AtomicU64>) -> io::Result<Self> {
        let file = OpenOptions::new().write(true).create_new(true).open(path)?;
        Ok(Self {
            file: BufWriter::with_capacity(BUFFER_BYTES, file),
            position: 0,
            written,
            sync,
        })
    }
}

impl Write for AppendFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.file.write(buf)?;
        self.position += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()?;
        self.written.store(self.position, Ordering::Relaxed);
        if self.sync {
            self.file.get_ref().sync_data()?;
        }
        Ok(())
    }
}

impl Seek for AppendFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        let target = match pos {
            SeekFrom::Current(0) | SeekFrom::End(0) => Some(self.position),
            SeekFrom::Start(p) => Some(p),
            _ => None,
        };
        match target {
            Some(p) if p == self.position => Ok(p),
            _ => Err(io::Error::new(
                io::ErrorKind::Unsupported,
                format!("run files are append-only: seek to {pos:?} refused"),
            )),
        }
    }

    fn stream_position(&mut self) -> io::Result<u64> {
        Ok(self.position)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_existing_file_and_backward_seeks() {
        let dir = std::env::temp_dir().join(format!("rs-append-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.bin");
        let _ = std::fs::remove_file(&path);
        let counter = Arc::new(AtomicU64::new(0));
        let mut f = AppendFile::create_new(&path, false, counter.clone()).unwrap();
        f.write_all(b"hello").unwrap();
        assert_eq!(f.stream_position().unwrap(), 5);
        assert!(f.seek(SeekFrom::Start(0)).is_err());
        assert_eq!(f.seek(SeekFrom::End(0)).unwrap(), 5);
        f.flush().unwrap();
        assert_eq!(counter.load(Ordering::Relaxed), 5);
        let again = AppendFile::create_new(&path, false, counter);
        assert_eq!(again.unwrap_err().kind(), io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read(&path).unwrap(), b"hello");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
