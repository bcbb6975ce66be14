//! The console's state: the recorder's last status (as its control socket sends it), what the
//! operator is editing, and the console's own log. Read by `view`, changed only by `update`.

use std::collections::VecDeque;

use serde::Deserialize;
use serde_json::Value;

use super::theme::Theme;
use crate::run::schema::SensorKind;

/// Console log lines kept.
pub const LOG_LINES: usize = 50;

/// The live view the recorder sends with `subscribe` `live: true`.
pub use crate::record::live::{LiveAlarm, LiveMarking, LiveScan, LiveView};
/// The recorder's status, in the recorder's own types (no mirror to drift).
pub use crate::record::status::{
    GpsStatus, ImuStatus, LinkState, OdometerStatus, SensorStatus, Status as RecorderStatus,
};

impl RecorderStatus {
    /// Parses one status line of the control socket (docs/control-protocol.md).
    pub fn from_json(v: &Value) -> Result<Self, serde_json::Error> {
        Self::deserialize(v)
    }

    /// Ground speed: GPS when it has one, else the odometer.
    pub fn speed_mps(&self) -> Option<f64> {
        self.nav.gps.speed_mps.or(self.nav.odometer.speed_mps)
    }

    pub fn scanners(&self) -> impl Iterator<Item = &SensorStatus> {
        self.sensors
            .iter()
            .filter(|s| matches!(s.kind, SensorKind::Lms111 | SensorKind::Lms400))
    }
}

/// Settings the operator is preparing for one scanner (applied with a key).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettingsDraft {
    pub frequency_hz: f64,
    pub resolution_deg: f64,
}

/// Structures the operator can mark start and end of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Structure {
    Tunnel,
    Bridge,
    Barrier,
}

impl Structure {
    pub const ALL: [Structure; 3] = [Structure::Tunnel, Structure::Bridge, Structure::Barrier];

    pub fn name(self) -> &'static str {
        match self {
            Structure::Tunnel => "tunnel",
            Structure::Bridge => "bridge",
            Structure::Barrier => "barrier",
        }
    }

    fn index(self) -> usize {
        match self {
            Structure::Tunnel => 0,
            Structure::Bridge => 1,
            Structure::Barrier => 2,
        }
    }
}

/// The whole console state.
#[derive(Debug, Clone)]
pub struct Model {
    pub status: Option<RecorderStatus>,
    /// Why the recorder cannot be reached, while it cannot.
    pub link_error: Option<String>,
    /// Scanner (index among `scanners()`) whose settings the keys change.
    pub selected_scanner: usize,
    pub draft: Option<SettingsDraft>,
    /// The device's (recorder's) last answer to a settings change.
    pub settings_answer: Option<Result<String, String>>,
    /// Structures currently open (started, not ended).
    pub open_structures: [bool; 3],
    /// A note being typed (`Some` while the note prompt is open).
    pub note: Option<String>,
    pub help: bool,
    pub low_bandwidth: bool,
    /// Output looked slow and low-bandwidth mode was offered once.
    pub offered_low_bandwidth: bool,
    pub theme: Theme,
    /// Frames drawn; drives the banner's flashing.
    pub frame: u64,
    /// Alarm count already acknowledged (rung); `None` until the first status.
    pub alarms_seen: Option<u64>,
    /// Frames left to show the alarm banner.
    pub banner_frames: u32,
    /// Recent (bytes, seconds) of the run file, for the data rate.
    pub size_history: VecDeque<(u64, f64)>,
    /// Console log, newest last.
    pub log: VecDeque<String>,
    pub quit: bool,
    /// Largest acceptable LMS400 gap when the recorder does not say, mm.
    pub max_gap_mm_default: f64,
    /// Console clock of the latest tick, s.
    pub now_s: f64,
    /// The scanner reconfigured last and when its data are valid again (console clock, s).
    pub settling: Option<(String, f64)>,
}

impl Model {
    pub fn new(theme: Theme, low_bandwidth: bool) -> Self {
        Self {
            status: None,
            link_error: None,
            selected_scanner: 0,
            draft: None,
            settings_answer: None,
            open_structures: [false; 3],
            note: None,
            help: false,
            low_bandwidth,
            offered_low_bandwidth: false,
            theme,
            frame: 0,
            alarms_seen: None,
            banner_frames: 0,
            size_history: VecDeque::new(),
            log: VecDeque::new(),
            quit: false,
            max_gap_mm_default: DEFAULT_MAX_GAP_MM,
            now_s: 0.0,
            settling: None,
        }
    }

    pub fn log(&mut self, line: impl Into<String>) {
        if self.log.len() == LOG_LINES {
            self.log.pop_front();
        }
        self.log.push_back(line.into());
    }

    pub fn is_open(&self, s: Structure) -> bool {
        self.open_structures[s.index()]
    }

    pub fn set_open(&mut self, s: Structure, open: bool) {
        self.open_structures[s.index()] = open;
    }

    /// The scanner the settings keys act on.
    pub fn selected(&self) -> Option<&SensorStatus> {
        self.status.as_ref()?.scanners().nth(self.selected_scanner)
    }

    /// Run-file growth over the recent statuses, bytes per second.
    pub fn data_rate_bps(&self) -> Option<f64> {
        let (b0, t0) = *self.size_history.front()?;
        let (b1, t1) = *self.size_history.back()?;
        (t1 - t0 > 0.5).then(|| b1.saturating_sub(b0) as f64 / (t1 - t0))
    }

    /// Time until the disk is full at the current data rate, seconds.
    pub fn time_left_s(&self) -> Option<f64> {
        let free = self.status.as_ref()?.free_disk_bytes? as f64;
        let rate = self.data_rate_bps().filter(|r| *r > 0.0)?;
        Some(free / rate)
    }

    /// Seconds until `scanner`'s data are valid after its reconfiguration, while it settles.
    pub fn settling_s(&self, scanner: &str) -> Option<f64> {
        let (name, until) = self.settling.as_ref()?;
        (name == scanner && *until > self.now_s).then(|| until - self.now_s)
    }

    pub fn max_gap_mm(&self) -> f64 {
        self.status
            .as_ref()
            .and_then(|s| s.live.as_ref())
            .and_then(|l| l.max_scan_gap_mm)
            .unwrap_or(self.max_gap_mm_default)
    }
}

/// After a frequency or resolution change a SICK LMS1xx needs about 30 s before its data are
/// valid (reference sheet sick-lms-protocol.md, "after a frequency/resolution change").
pub const LMS_SETTLING_S: f64 = 30.0;

/// Largest acceptable LMS400 gap between scans by default, mm: the thesis drove at 70 km/h
/// with a 52 mm gap at 370 Hz and found it fine for structure detail [thesis §3.7, Table 3.2].
pub const DEFAULT_MAX_GAP_MM: f64 = 55.0;
