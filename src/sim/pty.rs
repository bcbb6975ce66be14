//! Pseudo-terminals standing in for the serial sensors (GPS, IMU, odometer): the emulator
//! writes to the master side, a reader opens the slave path (`/dev/pts/N`) as it would open
//! `/dev/ttyUSB0`.
//!
//! The slave is put in raw mode (no echo, no CR/LF translation: binary Xbus and UBX frames
//! pass untouched) and kept open by the emulator so the line never hangs up between readers.
//! The master is non-blocking: when nobody reads and the line's buffer (≈ 4 kB) is full,
//! bytes are dropped and counted, as a real serial device with no listener loses them.

use std::fs::File;
use std::io::{ErrorKind, Write};
use std::os::fd::{FromRawFd, OwnedFd};
use std::path::PathBuf;

use thiserror::Error;

#[derive(Debug, Error)]
pub enum PtyError {
    #[error("openpty failed: {0}")]
    Open(std::io::Error),
    #[error("cannot name the pty slave: {0}")]
    Name(std::io::Error),
    #[error("cannot configure the pty: {0}")]
    Configure(std::io::Error),
}

/// One emulated serial line.
#[derive(Debug)]
pub struct Pty {
    master: File,
    _slave: OwnedFd,
    path: PathBuf,
    /// Bytes dropped because nobody read them.
    pub dropped_bytes: u64,
}

impl Pty {
    /// Opens a new pseudo-terminal pair in raw mode.
    pub fn open() -> Result<Pty, PtyError> {
        let (mut master, mut slave) = (-1, -1);
        // SAFETY: openpty writes two fds into the given pointers; name, termios and winsize
        // may be null (openpty(3)).
        let rc = unsafe {
            libc::openpty(
                &mut master,
                &mut slave,
                std::ptr::null_mut(),
                std::ptr::null(),
                std::ptr::null(),
            )
        };
        if rc != 0 {
            return Err(PtyError::Open(std::io::Error::last_os_error()));
        }
        // SAFETY: both fds were just returned by openpty and are owned by nobody else.
        let (master, slave) = unsafe { (File::from_raw_fd(master), OwnedFd::from_raw_fd(slave)) };
        let path = slave_path(&slave)?;
        make_raw(&slave)?;
        set_nonblocking(&master)?;
        Ok(Pty {
            master,
            _slave: slave,
            path,
            dropped_bytes: 0,
        })
    }

    /// The path a reader opens.
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }

    /// Writes `bytes` whole or drops them (never blocks).
    pub fn send(&mut self, bytes: &[u8]) {
        match self.master.write(bytes) {
            Ok(n) if n == bytes.len() => {}
            Ok(n) => self.dropped_bytes += (bytes.len() - n) as u64,
            Err(e) if e.kind() == ErrorKind::WouldBlock || e.kind() == ErrorKind::Interrupted => {
                self.dropped_bytes += bytes.len() as u64;
            }
            Err(e) => {
                tracing::debug!(%e, path = %self.path.display(), "pty write failed");
                self.dropped_bytes += bytes.len() as u64;
            }
        }
    }
}

fn slave_path(slave: &OwnedFd) -> Result<PathBuf, PtyError> {
    use std::os::fd::AsRawFd;
    let mut buf = vec![0u8; 256];
    // SAFETY: buf is writable for its length; ttyname_r NUL-terminates on success.
    let rc = unsafe { libc::ttyname_r(slave.as_raw_fd(), buf.as_mut_ptr().cast(), buf.len()) };
    if rc != 0 {
        return Err(PtyError::Name(std::io::Error::from_raw_os_error(rc)));
    }
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    buf.truncate(end);
    Ok(PathBuf::from(String::from_utf8_lossy(&buf).into_owned()))
}

fn make_raw(fd: &OwnedFd) -> Result<(), PtyError> {
    use std::os::fd::AsRawFd;
    // SAFETY: termios is plain data; tcgetattr fills it, cfmakeraw edits it in place.
    unsafe {
        let mut t: libc::termios = std::mem::zeroed();
        if libc::tcgetattr(fd.as_raw_fd(), &mut t) != 0 {
            return Err(PtyError::Configure(std::io::Error::last_os_error()));
        }
        libc::cfmakeraw(&mut t);
        if libc::tcsetattr(fd.as_raw_fd(), libc::TCSANOW, &t) != 0 {
            return Err(PtyError::Configure(std::io::Error::last_os_error()));
        }
    }
    Ok(())
}

fn set_nonblocking(f: &File) -> Result<(), PtyError> {
    use std::os::fd::AsRawFd;
    // SAFETY: fcntl on a valid fd with integer arguments.
    unsafe {
        let flags = libc::fcntl(f.as_raw_fd(), libc::F_GETFL);
        if flags < 0 || libc::fcntl(f.as_raw_fd(), libc::F_SETFL, flags | libc::O_NONBLOCK) < 0 {
            return Err(PtyError::Configure(std::io::Error::last_os_error()));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    #[test]
    fn bytes_written_come_out_of_the_slave_path_unchanged() {
        let mut pty = Pty::open().unwrap();
        let mut reader = std::fs::OpenOptions::new()
            .read(true)
            .open(pty.path())
            .unwrap();
        // CR LF and a 0xFA Xbus preamble must pass raw.
        let msg = b"$GPZDA,010203.00,02,03,2026,00,00*6B\r\n\xFA\xFF\x36\x00";
        pty.send(msg);
        let mut got = vec![0u8; msg.len()];
        reader.read_exact(&mut got).unwrap();
        assert_eq!(&got, msg);
        assert_eq!(pty.dropped_bytes, 0);
    }
}
