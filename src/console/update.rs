//! `update(model, msg) -> Option<Cmd>`: every change of the console's state, pure (no I/O, no
//! clock: times come in the messages), so it is tested without a terminal or a recorder.

use super::keys::{action, Action};
use super::model::{Model, SettingsDraft, Structure, LMS_SETTLING_S};
use super::msg::{Answered, Cmd, Msg};
use crate::control::Request;
use crate::run::schema::SensorKind;
use crate::sensors::lms::{validate, Model as LmsModel};

/// Subscription rate, normal and low-bandwidth, Hz.
pub const STATUS_HZ: f64 = 5.0;
pub const STATUS_HZ_LOW_BANDWIDTH: f64 = 1.0;
/// Frames the alarm banner stays up (about 10 s at 5 frames/s).
pub const BANNER_FRAMES: u32 = 50;
/// A frame slower than this to reach the terminal means a slow link, ms.
pub const SLOW_DRAW_MS: f64 = 150.0;
/// Seconds of run-file sizes kept for the data rate.
const RATE_WINDOW_S: f64 = 10.0;

/// LMS111 choices [SICK LMS1xx operating instructions: 25 Hz/0.25° or 50 Hz/0.5°].
const LMS111_FREQUENCIES_HZ: &[f64] = &[25.0, 50.0];
const LMS111_RESOLUTIONS_DEG: &[f64] = &[0.25, 0.5];
/// LMS400 choices within 200–500 Hz and 0.1–1° (the thesis' 370 Hz/0.25°, 500 Hz/0.3636°).
const LMS400_FREQUENCIES_HZ: &[f64] = &[250.0, 300.0, 370.0, 400.0, 500.0];
const LMS400_RESOLUTIONS_DEG: &[f64] = &[0.1, 0.2, 0.25, 0.3636, 0.5, 1.0];

fn lms_model(kind: SensorKind) -> Option<LmsModel> {
    match kind {
        SensorKind::Lms111 => Some(LmsModel::Lms111),
        SensorKind::Lms400 => Some(LmsModel::Lms400),
        SensorKind::Gps | SensorKind::Imu | SensorKind::Odometer | SensorKind::Camera => None,
    }
}

fn next_after(choices: &[f64], current: f64) -> f64 {
    choices
        .iter()
        .copied()
        .find(|c| *c > current + 1e-9)
        .or_else(|| choices.first().copied())
        .unwrap_or(current)
}

/// The state change for one message, and what the loop must do about it.
pub fn update(model: &mut Model, msg: Msg) -> Option<Cmd> {
    match msg {
        Msg::Key(key) => action(key, model.note.is_some()).and_then(|a| act(model, a)),
        Msg::Tick { draw_ms, now_s } => {
            model.frame += 1;
            model.now_s = now_s;
            model.banner_frames = model.banner_frames.saturating_sub(1);
            if draw_ms > SLOW_DRAW_MS && !model.low_bandwidth && !model.offered_low_bandwidth {
                model.offered_low_bandwidth = true;
                model.log(format!(
                    "output is slow ({draw_ms:.0} ms a frame): press L for low-bandwidth mode"
                ));
            }
            None
        }
        Msg::Status { status, now_s } => {
            model.link_error = None;
            if let Some(b) = status.file_bytes {
                model.size_history.push_back((b, now_s));
                while model
                    .size_history
                    .front()
                    .is_some_and(|(_, t)| now_s - t > RATE_WINDOW_S)
                {
                    model.size_history.pop_front();
                }
            } else {
                model.size_history.clear();
            }
            let alarm = status.live.as_ref().and_then(|l| l.alarm.clone());
            model.status = Some(*status);
            let count = alarm.as_ref().map_or(0, |a| a.count);
            let seen = model.alarms_seen.replace(count);
            match (seen, alarm) {
                (Some(seen), Some(a)) if a.count > seen => {
                    model.banner_frames = BANNER_FRAMES;
                    model.log(format!(
                        "ALARM marker fade {:.2} at {:+.2} m, chainage {}",
                        a.hit.fade,
                        a.hit.lateral_m,
                        a.chainage_m.map_or("-".into(), |c| format!("{c:.0} m"))
                    ));
                    Some(Cmd::Bell)
                }
                _ => None,
            }
        }
        Msg::LinkLost(why) => {
            if model.link_error.as_deref() != Some(why.as_str()) {
                model.log(format!("recorder: {why}"));
            }
            model.link_error = Some(why);
            None
        }
        Msg::Answer { what, result } => {
            match &result {
                Ok(t) => model.log(format!("ok: {t}")),
                Err(e) => model.log(format!("refused: {e}")),
            }
            if what == Answered::Settings {
                if result.is_ok() {
                    // The answer names the scanner first ("lms111: 25 Hz, 0.25°").
                    let name = model.selected().map(|s| s.name.clone());
                    model.settling = name.map(|n| (n, model.now_s + LMS_SETTLING_S));
                }
                model.settings_answer = Some(result);
            }
            None
        }
    }
}

fn event(label: String, text: String) -> Cmd {
    Cmd::Send {
        request: Request::Event {
            kind: None,
            label: Some(label),
            text: Some(text),
        },
        what: Answered::Event,
    }
}

fn act(model: &mut Model, a: Action) -> Option<Cmd> {
    match a {
        Action::Quit => {
            model.quit = true;
            Some(Cmd::Quit)
        }
        Action::ToggleHelp => {
            model.help = !model.help;
            None
        }
        Action::ToggleLowBandwidth => {
            model.low_bandwidth = !model.low_bandwidth;
            model.log(if model.low_bandwidth {
                "low-bandwidth mode: 1 frame/s, no canvas, no animation"
            } else {
                "normal mode"
            });
            Some(Cmd::Resubscribe {
                rate_hz: if model.low_bandwidth {
                    STATUS_HZ_LOW_BANDWIDTH
                } else {
                    STATUS_HZ
                },
            })
        }
        Action::NextScanner => {
            let n = model.status.as_ref().map_or(0, |s| s.scanners().count());
            model.selected_scanner = if n == 0 {
                0
            } else {
                (model.selected_scanner + 1) % n
            };
            model.draft = None;
            model.settings_answer = None;
            None
        }
        Action::NextFrequency | Action::NextResolution => {
            let s = model.selected()?;
            let kind = lms_model(s.kind)?;
            let (freqs, ress) = match kind {
                LmsModel::Lms111 => (LMS111_FREQUENCIES_HZ, LMS111_RESOLUTIONS_DEG),
                LmsModel::Lms400 => (LMS400_FREQUENCIES_HZ, LMS400_RESOLUTIONS_DEG),
            };
            let current = model.draft.unwrap_or(SettingsDraft {
                frequency_hz: s.lms.and_then(|l| l.frequency_hz).unwrap_or(freqs[0]),
                resolution_deg: s.lms.and_then(|l| l.resolution_deg).unwrap_or(ress[0]),
            });
            let mut d = current;
            if a == Action::NextFrequency {
                d.frequency_hz = next_after(freqs, current.frequency_hz);
            } else {
                d.resolution_deg = next_after(ress, current.resolution_deg);
            }
            model.draft = Some(d);
            model.settings_answer = None;
            None
        }
        Action::ApplySettings => {
            let d = model.draft?;
            let s = model.selected()?;
            let name = s.name.clone();
            let kind = lms_model(s.kind)?;
            if let Err(e) = validate(kind, d.frequency_hz, d.resolution_deg) {
                model.settings_answer = Some(Err(e.to_string()));
                return None;
            }
            model.draft = None;
            model.log(format!(
                "{name}: asking for {} Hz, {}°",
                d.frequency_hz, d.resolution_deg
            ));
            Some(Cmd::Send {
                request: Request::Reconfigure {
                    scanner: name,
                    frequency_hz: d.frequency_hz,
                    resolution_deg: d.resolution_deg,
                },
                what: Answered::Settings,
            })
        }
        Action::CancelSettings => {
            model.draft = None;
            None
        }
        Action::Structure(s) => {
            let open = !model.is_open(s);
            model.set_open(s, open);
            let edge = if open { "start" } else { "end" };
            model.log(format!("mark {} {edge}", s.name()));
            Some(event(
                format!("{}_{edge}", s.name()),
                format!("{} {edge}", s.name()),
            ))
        }
        Action::LaneChange => {
            model.log("mark lane change");
            Some(event("lane_change".into(), "lane change".into()))
        }
        Action::StartNote => {
            model.note = Some(String::new());
            None
        }
        Action::NoteChar(c) => {
            if let Some(n) = model.note.as_mut() {
                n.push(c);
            }
            None
        }
        Action::NoteBackspace => {
            if let Some(n) = model.note.as_mut() {
                n.pop();
            }
            None
        }
        Action::NoteCancel => {
            model.note = None;
            None
        }
        Action::NoteSubmit => {
            let text = model.note.take()?;
            if text.trim().is_empty() {
                return None;
            }
            model.log(format!("note: {text}"));
            Some(event("note".into(), text))
        }
    }
}

/// Every structure the operator can mark, for the help and the tests.
pub fn structures() -> [Structure; 3] {
    Structure::ALL
}
