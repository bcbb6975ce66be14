//! Support for the recorder's end-to-end tests: the LMS emulator as a process, a real
//! pseudo-terminal fed with a real receiver log, a survey file, and the recorder process.

#![allow(dead_code)]

use std::io::{BufRead, BufReader, Write};
use std::os::fd::{FromRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

pub const BIN: &str = env!("CARGO_BIN_EXE_roadscan");

pub fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rs-rec-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A free loopback port (bound, then released).
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// `roadscan sim --lms111 127.0.0.1:PORT`, waiting until it listens.
pub struct Sim(pub Child);

impl Sim {
    pub fn start(port: u16) -> Sim {
        let mut child = Command::new(BIN)
            .args(["sim", "--lms111", &format!("127.0.0.1:{port}")])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let out = child.stdout.take().unwrap();
        let mut line = String::new();
        BufReader::new(out).read_line(&mut line).unwrap();
        assert!(line.contains("listening"), "emulator said {line:?}");
        Sim(child)
    }

    /// `roadscan sim --scene SCENE` on free loopback ports, its addresses and pseudo-terminals
    /// in the state file `state`, waiting until that file is written.
    pub fn scene(scene: &Path, state: &Path) -> Sim {
        let child = Command::new(BIN)
            .arg("sim")
            .arg("--scene")
            .arg(scene)
            .args([
                "--lms111",
                "127.0.0.1:0",
                "--lms400",
                "127.0.0.1:0",
                "--camera",
                "127.0.0.1:0",
                "--state",
            ])
            .arg(state)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let sim = Sim(child);
        wait_for(state, Duration::from_secs(10));
        sim
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A pseudo-terminal whose master side writes `lines` (cycled) at `period`, with
/// `garbage` written before every `garbage_every`-th line.
pub struct FedPty {
    pub path: PathBuf,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<u64>>,
}

impl FedPty {
    pub fn start(
        lines: Vec<Vec<u8>>,
        period: Duration,
        garbage: &'static [u8],
        every: usize,
    ) -> Self {
        let mut master = -1;
        let mut slave = -1;
        // SAFETY: openpty writes two descriptors; name/termios/winsize may be null.
        let rc = unsafe {
            libc::openpty(
                &mut master,
                &mut slave,
                std::ptr::null_mut(),
                std::ptr::null(),
                std::ptr::null(),
            )
        };
        assert_eq!(rc, 0, "openpty: {}", std::io::Error::last_os_error());
        // SAFETY: termios is plain data; tcgetattr/tcsetattr/fcntl act on our fresh descriptors.
        unsafe {
            let mut t: libc::termios = std::mem::zeroed();
            libc::tcgetattr(slave, &mut t);
            libc::cfmakeraw(&mut t);
            libc::tcsetattr(slave, libc::TCSANOW, &t);
            let flags = libc::fcntl(master, libc::F_GETFL);
            libc::fcntl(master, libc::F_SETFL, flags | libc::O_NONBLOCK);
        }
        // SAFETY: both descriptors are fresh and owned here.
        let (master, slave) =
            unsafe { (OwnedFd::from_raw_fd(master), OwnedFd::from_raw_fd(slave)) };
        let path = std::fs::read_link(format!(
            "/proc/self/fd/{}",
            std::os::fd::AsRawFd::as_raw_fd(&slave)
        ))
        .unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = stop.clone();
        let thread = std::thread::spawn(move || {
            let _slave = slave; // keeps the line open between recorder reopenings
            let mut m = std::fs::File::from(master);
            let mut garbage_bytes = 0u64;
            for (i, line) in lines.iter().cycle().enumerate() {
                if stop2.load(Ordering::Relaxed) {
                    break;
                }
                if every > 0 && i % every == every - 1 {
                    let _ = m.write_all(garbage);
                    garbage_bytes += garbage.len() as u64;
                }
                let _ = m.write_all(line);
                std::thread::sleep(period);
            }
            garbage_bytes
        });
        FedPty {
            path,
            stop,
            thread: Some(thread),
        }
    }

    /// Stops feeding; returns the garbage bytes written.
    pub fn stop(&mut self) -> u64 {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().map_or(0, |t| t.join().unwrap())
    }
}

impl Drop for FedPty {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Sentence lines (CR LF kept) of a real receiver log in tests/data/gpsd-nmea.
pub fn gpsd_lines(log: &str) -> Vec<Vec<u8>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/gpsd-nmea")
        .join(log);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    bytes
        .split_inclusive(|&b| b == b'\n')
        .filter(|l| l.first() == Some(&b'$'))
        .map(<[u8]>::to_vec)
        .collect()
}

pub fn survey(dir: &Path, lms_port: u16, gps: Option<&Path>) -> PathBuf {
    let mut text = format!(
        "[run]\noperator = \"test\"\nroute = \"e2e\"\n\n[[lms]]\nname = \"lms111\"\nmodel = \"lms111\"\naddress = \"127.0.0.1:{lms_port}\"\nfrequency_hz = 50.0\nresolution_deg = 0.5\n"
    );
    if let Some(gps) = gps {
        text.push_str(&format!(
            "\n[[serial]]\nname = \"gps\"\nkind = \"gps\"\nprotocol = \"nmea\"\ndevice = \"{}\"\nbaud = 4800\nrate_hz = 1.0\n",
            gps.display()
        ));
    }
    let path = dir.join("survey.toml");
    std::fs::write(&path, text).unwrap();
    path
}

pub fn record_cmd(survey: &Path, out: &Path, socket: &Path, duration_s: f64) -> Command {
    let mut c = Command::new(BIN);
    c.arg("record")
        .arg("--config")
        .arg(survey)
        .arg("--out")
        .arg(out)
        .arg("--socket")
        .arg(socket)
        .arg("--duration")
        .arg(duration_s.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// Waits until the socket exists (the recorder is up), at most `timeout`.
pub fn wait_for(path: &Path, timeout: Duration) {
    let t0 = Instant::now();
    while !path.exists() {
        assert!(t0.elapsed() < timeout, "{} never appeared", path.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub fn info_json(run: &Path) -> serde_json::Value {
    let out = Command::new(BIN)
        .arg("info")
        .arg(run)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "info: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

pub fn channel<'a>(info: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    info["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no channel {name} in {info}"))
}

pub fn utc_now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
}
