//! The recorder's live view of the road: the real-time monitor run on every LMS111 scan, the
//! marker-fade alarm it feeds, and a decimated copy of each scanner's latest scan in the
//! vehicle frame for the console's cross-section and remission strip.
//!
//! It runs inside the recorder, not the console, so an alarm is in the run even when no
//! console is attached. The console asks for [`LiveView`] with `{"cmd":"subscribe",
//! "live":true}` (docs/control-protocol.md).

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::fade_alarm::{FadeAlarm, FadeAlarmConfig, FadeAlarmHit};
use super::run_state::Shared;
use crate::monitor::cartesian::{to_vehicle, vehicle_from_scanner, Mounting, PolarScan};
use crate::monitor::cartesian::{ScanPoint, Transform2};
use crate::monitor::{Monitor, MonitorConfig};
use crate::run::schema::{Event, EventKind};
use crate::sensors::lms::client::Scan;
use crate::survey::{LmsModel, SurveyFile};

/// Every n-th echo goes into the live view (541 LMS111 beams → 136 points).
pub const LIVE_DECIMATION: usize = 4;
/// A scanner's live copy is refreshed at most this often (the console draws at ≤ 10 Hz).
pub const LIVE_REFRESH: Duration = Duration::from_millis(50);

/// The latest scan of one scanner, decimated, in the vehicle frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LiveScan {
    pub name: String,
    pub model: String,
    /// The scanner's optical centre in the vehicle frame (calibration offsets), mm.
    pub origin_mm: [i32; 2],
    /// `[y_mm, z_mm, remission 0…255]` of every [`LIVE_DECIMATION`]-th echo, beam order.
    pub points: Vec<[i32; 3]>,
}

/// One marking the monitor found in the latest LMS111 scan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LiveMarking {
    /// Lateral distance of its centre from the vehicle centre line (y left), m.
    pub lateral_m: f64,
    pub width_m: f64,
    pub remission: f64,
    pub fade: Option<f64>,
    /// Passed the fuzzy line filter (a painted line, not a patch or a sewer cover).
    pub is_line: bool,
}

/// The last marker-fade alarm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LiveAlarm {
    /// Alarms since the recorder started (the console rings when it grows).
    pub count: u64,
    pub hit: FadeAlarmHit,
    /// Host receive time of the telegram that fired it to the decision, ms.
    pub latency_ms: f64,
    pub chainage_m: Option<f64>,
    pub lat_deg: Option<f64>,
    pub lon_deg: Option<f64>,
    /// Recorder's UTC at the alarm, ns.
    pub utc_ns: u64,
}

/// What the console shows live.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LiveView {
    pub scans: Vec<LiveScan>,
    pub markings: Vec<LiveMarking>,
    /// Remission of the bare road in the latest LMS111 scan, 0…1.
    pub road_remission: Option<f64>,
    pub fade_alarm_above: f64,
    pub max_scan_gap_mm: Option<f64>,
    pub alarm: Option<LiveAlarm>,
}

struct LiveScanner {
    model: LmsModel,
    /// `None`: the calibration gives no mount (no live view).
    from_scanner: Option<Transform2>,
    last: Option<Instant>,
    view: LiveScan,
}

/// Monitor, alarm and latest scans, owned by [`Shared::live`].
pub struct Live {
    scanners: Vec<LiveScanner>,
    /// `None` without a calibrated LMS111.
    monitor: Option<Monitor>,
    alarm: FadeAlarm,
    points: Vec<ScanPoint>,
    view: LiveView,
}

/// A scanner's mounting from the survey's calibration (`[calibration.<name>]`;
/// docs/mounting.md); `None`, with a warning, when it gives none: that scanner's live view and
/// (for the LMS111) the monitor stay off, the recording goes on.
pub fn mounting_from_calibration(survey: &SurveyFile, name: &str) -> Option<Mounting> {
    let mount = survey.calibration.scanners.get(name).and_then(|s| s.mount);
    if mount.is_none() {
        tracing::warn!(
            "{}: no mount in [calibration.{name}] (y_m, z_m, roll_deg): no live view of {name}",
            survey.path.display()
        );
    }
    mount.map(|m| m.mounting())
}

fn mm(m: f64) -> i32 {
    (m * 1000.0).round() as i32
}

fn decimate(points: &[ScanPoint], out: &mut Vec<[i32; 3]>) {
    out.clear();
    out.extend(points.iter().step_by(LIVE_DECIMATION).map(|p| {
        let rem = if p.remission.is_finite() {
            (p.remission.clamp(0.0, 1.0) * 255.0).round() as i32
        } else {
            -1
        };
        [mm(p.y_m), mm(p.z_m), rem]
    }));
}

impl Live {
    pub fn new(survey: &SurveyFile) -> Self {
        let s = &survey.survey;
        let scanners: Vec<LiveScanner> = s
            .lms
            .iter()
            .map(|l| {
                let from_scanner =
                    mounting_from_calibration(survey, &l.name).map(|m| vehicle_from_scanner(&m));
                let (y, z) = from_scanner.map_or((0.0, 0.0), |t| t.origin());
                LiveScanner {
                    model: l.model,
                    from_scanner,
                    last: None,
                    view: LiveScan {
                        name: l.name.clone(),
                        model: match l.model {
                            LmsModel::Lms111 => "LMS111".into(),
                            LmsModel::Lms400 => "LMS400".into(),
                        },
                        origin_mm: [mm(y), mm(z)],
                        points: Vec::new(),
                    },
                }
            })
            .collect();
        let alarm_cfg = FadeAlarmConfig {
            threshold: s
                .monitor
                .fade_alarm_above
                .unwrap_or(FadeAlarmConfig::default().threshold),
            ..FadeAlarmConfig::default()
        };
        let monitor = s
            .lms
            .iter()
            .find(|l| l.model == LmsModel::Lms111)
            .and_then(|l| survey.calibration.scanners.get(&l.name)?.mount)
            .map(|m| {
                let mut cfg = MonitorConfig::new(m.mounting());
                cfg.fade.flag_above = alarm_cfg.threshold;
                Monitor::new(cfg)
            });
        Self {
            scanners,
            monitor,
            alarm: FadeAlarm::new(alarm_cfg),
            points: Vec::new(),
            view: LiveView {
                fade_alarm_above: alarm_cfg.threshold,
                max_scan_gap_mm: s.monitor.max_scan_gap_mm,
                ..LiveView::default()
            },
        }
    }

    /// One scan of scanner `index` (survey order): the monitor on an LMS111 scan, the live
    /// copy when due. `Some` when the marker-fade alarm fires on this scan.
    pub fn scan(&mut self, index: usize, scan: &Scan, at: Instant) -> Option<FadeAlarmHit> {
        let sc = self.scanners.get_mut(index)?;
        let due = sc
            .last
            .is_none_or(|t| at.saturating_duration_since(t) >= LIVE_REFRESH);
        match (sc.model, scan) {
            (LmsModel::Lms111, Scan::Lmd(data)) => {
                let section = self.monitor.as_mut()?.process_scan_data(data).ok()?;
                let hit = self.alarm.observe(&section.stripes);
                if due {
                    sc.last = Some(at);
                    decimate(&section.points, &mut sc.view.points);
                    self.view.road_remission = section
                        .stripes
                        .first()
                        .map(|s| f64::from(s.stripe.background_remission));
                    self.view.markings.clear();
                    self.view
                        .markings
                        .extend(section.stripes.iter().map(|s| LiveMarking {
                            lateral_m: s.stripe.centre_y_m(),
                            width_m: s.stripe.width_m(),
                            remission: f64::from(s.stripe.mean_remission),
                            fade: s.fade,
                            is_line: s.is_line,
                        }));
                }
                hit
            }
            (_, Scan::Lmd(data)) if due => {
                sc.last = Some(at);
                let dist = data.channel_16bit(b"DIST1")?;
                let ranges: Vec<f32> = (0..dist.values.len())
                    .map(|i| (dist.scaled(i).unwrap_or(0.0) / 1000.0) as f32)
                    .collect();
                let rem: Vec<f32> = data
                    .channel_8bit(b"RSSI1")
                    .map(|c| c.values.iter().map(|&v| f32::from(v) / 255.0).collect())
                    .unwrap_or_default();
                let polar = PolarScan {
                    start_angle_deg: dist.start_angle_deg(),
                    step_deg: dist.angular_step_deg(),
                    ranges_m: &ranges,
                    remission: if rem.len() == ranges.len() { &rem } else { &[] },
                };
                let Some(from_scanner) = &sc.from_scanner else {
                    return None;
                };
                to_vehicle(&polar, from_scanner, &mut self.points);
                decimate(&self.points, &mut sc.view.points);
                None
            }
            (_, Scan::Lms400(s)) if due => {
                let from_scanner = sc.from_scanner?;
                sc.last = Some(at);
                self.points.clear();
                for i in 0..s.len() {
                    let Some(r) = s.range_m(i).filter(|r| *r > 0.0) else {
                        continue;
                    };
                    let (sin, cos) = s.angle_deg(i).to_radians().sin_cos();
                    let (y_m, z_m) = from_scanner.apply(r * cos, r * sin);
                    let remission = s
                        .remissions
                        .get(i)
                        .map_or(f32::NAN, |&v| f32::from(v) / 255.0);
                    self.points.push(ScanPoint {
                        index: i as u32,
                        y_m,
                        z_m,
                        remission,
                        range_m: r as f32,
                        ..ScanPoint::default()
                    });
                }
                decimate(&self.points, &mut sc.view.points);
                None
            }
            _ => None,
        }
    }

    /// Notes a fired alarm in the view.
    pub fn alarmed(&mut self, alarm: LiveAlarm) {
        self.view.alarm = Some(alarm);
    }

    pub fn alarms(&self) -> u64 {
        self.view.alarm.as_ref().map_or(0, |a| a.count)
    }

    /// A copy for the status subscription.
    pub fn view(&self) -> LiveView {
        let mut v = self.view.clone();
        v.scans = self.scanners.iter().map(|s| s.view.clone()).collect();
        v
    }
}

/// The recorder's hook, called for every telegram of scanner `index`: runs the monitor and,
/// when the fade alarm fires, writes an alarm event (chainage, position, remission) into the
/// run and the status.
pub fn on_scan(shared: &Shared, index: usize, scan: &Scan, at: Instant) {
    let hit = match shared.live.lock() {
        Ok(mut live) => live.scan(index, scan, at),
        Err(_) => None,
    };
    let Some(hit) = hit else { return };
    let latency_ms = at.elapsed().as_secs_f64() * 1e3;
    let (chainage_m, lat_deg, lon_deg) = shared
        .status
        .lock()
        .map(|st| {
            (
                st.nav.odometer.distance_m,
                st.nav.gps.lat_deg,
                st.nav.gps.lon_deg,
            )
        })
        .unwrap_or_default();
    let text = format!(
        "marking faded: fade {:.2} > {:.2} at {:+.2} m, remission {:.2} (road {:.2})",
        hit.fade, hit.threshold, hit.lateral_m, hit.remission, hit.road_remission
    );
    let mut event = Event::new(EventKind::Alarm, text).label("marker_fade");
    event.detail = serde_json::to_value(hit).ok().map(|mut d| {
        if let Some(o) = d.as_object_mut() {
            o.insert("latency_ms".into(), latency_ms.into());
        }
        d
    });
    if let Ok(mut live) = shared.live.lock() {
        let count = live.alarms() + 1;
        live.alarmed(LiveAlarm {
            count,
            hit,
            latency_ms,
            chainage_m,
            lat_deg,
            lon_deg,
            utc_ns: shared.clock.utc_ns(Instant::now()),
        });
    }
    shared.event(event);
}
