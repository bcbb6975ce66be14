//! End to end: `roadscan console --sim` in tmux against the emulator (send-keys,
//! capture-pane). Switch the LMS111 to 25 Hz/0.25° and see the console and the emulator report
//! it; mark a bridge start and end and find both in the run; detach, see the recording go on,
//! reattach. Also draws the panels on `TestBackend` from the live recorder's status.

use std::io::{BufRead, BufReader, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use roadscan::console::theme::{Palette, Theme};
use roadscan::console::{update, Model, Msg, RecorderStatus};
use roadscan::run::reader::{read_run, RunItem};

const BIN: &str = env!("CARGO_BIN_EXE_roadscan");

struct Tmux {
    server: String,
}

impl Tmux {
    fn new() -> Self {
        let ok = Command::new("tmux")
            .arg("-V")
            .output()
            .is_ok_and(|o| o.status.success());
        assert!(
            ok,
            "tmux is not installed: this test drives the console in tmux (apt-get install tmux; .ci/run installs it)"
        );
        Self {
            server: format!("roadscan-test-{}", std::process::id()),
        }
    }

    fn tmux(&self, args: &[&str]) -> std::process::Output {
        Command::new("tmux")
            .arg("-L")
            .arg(&self.server)
            .args(args)
            .output()
            .unwrap()
    }

    fn start(&self, session: &str, cmd: &str) {
        let o = self.tmux(&[
            "new-session",
            "-d",
            "-s",
            session,
            "-x",
            "100",
            "-y",
            "30",
            cmd,
        ]);
        assert!(
            o.status.success(),
            "tmux: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }

    fn pane(&self, session: &str) -> String {
        String::from_utf8_lossy(&self.tmux(&["capture-pane", "-p", "-t", session]).stdout)
            .into_owned()
    }

    fn keys(&self, session: &str, keys: &[&str]) {
        let mut a = vec!["send-keys", "-t", session];
        a.extend_from_slice(keys);
        self.tmux(&a);
    }

    fn alive(&self, session: &str) -> bool {
        self.tmux(&["has-session", "-t", session]).status.success()
    }

    fn wait_pane(&self, session: &str, what: &str, all: &[&str]) -> String {
        wait(what, || {
            let p = self.pane(session);
            all.iter().all(|s| p.contains(s)).then_some(p)
        })
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.tmux(&["kill-server"]);
    }
}

/// Stops the recorder the console started (its watchdog then ends the emulator), also when
/// the test fails half-way.
struct StopRecorder(PathBuf);

impl Drop for StopRecorder {
    fn drop(&mut self) {
        if self.0.exists() {
            let _ = Command::new(BIN)
                .args(["stop", "--socket"])
                .arg(&self.0)
                .output();
        }
    }
}

fn wait<T>(what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let t0 = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn status_json(socket: &Path, live: bool) -> serde_json::Value {
    let mut s = UnixStream::connect(socket).unwrap();
    let req = if live {
        "{\"cmd\":\"subscribe\",\"rate_hz\":5,\"live\":true}\n"
    } else {
        "{\"cmd\":\"status\"}\n"
    };
    s.write_all(req.as_bytes()).unwrap();
    let mut line = String::new();
    BufReader::new(s).read_line(&mut line).unwrap();
    serde_json::from_str(&line).unwrap()
}

fn screen(m: &Model) -> String {
    let mut t = Terminal::new(TestBackend::new(80, 24)).unwrap();
    t.draw(|f| f.render_widget(m, f.area())).unwrap();
    let b = t.backend().buffer().clone();
    (0..24)
        .map(|y| {
            (0..80)
                .map(|x| b[(x, y)].symbol().to_owned())
                .collect::<String>()
                + "\n"
        })
        .collect()
}

#[test]
fn console_in_tmux_drives_the_emulated_survey() {
    let tmux = Tmux::new();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir: PathBuf =
        std::env::temp_dir().join(format!("roadscan-console-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (p111, p400) = (free_port(), free_port());
    let survey = std::fs::read_to_string(root.join("samples/survey.toml"))
        .unwrap()
        .replace("127.0.0.1:2111", &format!("127.0.0.1:{p111}"))
        .replace("127.0.0.1:2112", &format!("127.0.0.1:{p400}"));
    let survey_path = dir.join("survey.toml");
    std::fs::write(&survey_path, survey).unwrap();
    let socket = dir.join("control.sock");
    let _stop = StopRecorder(socket.clone());
    let runs = dir.join("runs");
    let common = format!(
        "--socket {} --sim-state {}",
        socket.display(),
        dir.join("sim.json").display()
    );
    let console = format!(
        "cd {} && {BIN} console --sim urban-street --config {} --runs-dir {} {common}",
        root.display(),
        survey_path.display(),
        runs.display()
    );
    tmux.start("c1", &console);
    tmux.wait_pane(
        "c1",
        "the console showing both scanners streaming",
        &["LMS111", "LMS400", "streaming", "● REC"],
    );

    // The panels, drawn from the live recorder's status on TestBackend.
    let mut m = Model::new(Theme::new(Palette::Indexed256), false);
    wait("the LMS111 at its rate", || {
        let v = status_json(&socket, false);
        let r = v["sensors"]
            .as_array()?
            .iter()
            .find(|s| s["name"] == "lms111")?["rate_hz"]
            .as_f64()?;
        (45.0..=55.0).contains(&r).then_some(())
    });
    for i in 0..3 {
        let v = status_json(&socket, true);
        let status = Box::new(RecorderStatus::from_json(&v).unwrap());
        update(
            &mut m,
            Msg::Status {
                status,
                now_s: f64::from(i),
            },
        );
        std::thread::sleep(Duration::from_millis(600));
    }
    let s = screen(&m);
    // The emulator streams at the survey's 50 Hz (the rate is measured over 2 s: 45–55).
    let line = s
        .lines()
        .find(|l| l.contains("LMS111   streaming"))
        .unwrap_or_else(|| panic!("{s}"));
    let rate: f64 = line
        .split_whitespace()
        .find_map(|w| w.strip_suffix("/50"))
        .and_then(|r| r.parse().ok())
        .unwrap_or_else(|| panic!("no rate/50 in {line:?}"));
    assert!((45.0..=55.0).contains(&rate), "{line}");
    assert!(
        s.contains("fix GPS"),
        "emulator's GGA has fix quality 1:\n{s}"
    );
    // The scene's origin is -33.8700, 151.2100 and its route 300 m long.
    assert!(s.contains("lat -33.86") || s.contains("lat -33.87"), "{s}");
    // 40 km/h (the scene's speed) at 500 Hz: 22 mm between LMS400 scans.
    assert!(s.contains("LMS400 22 mm"), "{s}");
    assert!(s.contains(".mcap"), "{s}");

    // Settings: 25 Hz / 0.25° through the protocol, seen by the console and the emulator.
    tmux.keys("c1", &["f", "r"]);
    tmux.wait_pane("c1", "the settings draft", &["25 Hz 0.25° Enter"]);
    tmux.keys("c1", &["Enter"]);
    tmux.wait_pane(
        "c1",
        "the device's answer",
        &["lms111: 25 Hz, 0.25°", "25 Hz 0.2500°"],
    );
    let out = Command::new(BIN)
        .args(["lms", &format!("127.0.0.1:{p111}"), "config"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("25 Hz, 0.25°"), "emulator says: {text}");

    // A bridge, start and end.
    tmux.keys("c1", &["b"]);
    std::thread::sleep(Duration::from_millis(700));
    tmux.keys("c1", &["b"]);
    wait("both marks in the status", || {
        let v = status_json(&socket, false);
        let labels: Vec<String> = v["events"]
            .as_array()?
            .iter()
            .filter_map(|e| e["label"].as_str().map(str::to_owned))
            .collect();
        (labels.contains(&"bridge_start".into()) && labels.contains(&"bridge_end".into()))
            .then_some(())
    });

    // Detach: the recording goes on.
    tmux.keys("c1", &["q"]);
    wait("the console to exit", || (!tmux.alive("c1")).then_some(()));
    let before = status_json(&socket, false)["file_bytes"].as_u64().unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let after = status_json(&socket, false);
    assert_eq!(after["recording"], true);
    assert!(
        after["file_bytes"].as_u64().unwrap() > before,
        "the run stopped growing"
    );

    // Reattach.
    tmux.start("c2", &format!("{BIN} console {common}"));
    tmux.wait_pane(
        "c2",
        "the reattached console",
        &["● REC", "LMS111", "streaming"],
    );
    tmux.keys("c2", &["q"]);

    // Stop, then the marks are in the run with chainage and position.
    let out = Command::new(BIN)
        .args(["stop", "--socket"])
        .arg(&socket)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    wait("the recorder to end", || (!socket.exists()).then_some(()));
    let run = std::fs::read_dir(&runs)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "mcap"))
        .expect("a run in the runs directory");
    let mut marks = Vec::new();
    read_run(&run, |item| {
        if let RunItem::Message { channel, data, .. } = item {
            if channel.topic == "/events" {
                let v: serde_json::Value = serde_json::from_slice(data).unwrap();
                if v["kind"] == "mark" {
                    marks.push(v);
                }
            }
        }
    })
    .unwrap();
    let labels: Vec<&str> = marks.iter().filter_map(|m| m["label"].as_str()).collect();
    assert_eq!(labels, ["bridge_start", "bridge_end"], "{marks:?}");
    for m in &marks {
        assert!(
            m["chainage_m"].as_f64().is_some() && m["lat_deg"].as_f64().is_some(),
            "{m}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
