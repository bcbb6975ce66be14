//! Console state and screens: `update` on keys and statuses, panels drawn on `TestBackend`,
//! and the alarm banner fed by the recorder's live monitor driving the emulator's World.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use serde_json::json;

use super::model::{Model, RecorderStatus};
use super::msg::{Answered, Cmd, Msg};
use super::theme::{Palette, Theme};
use super::update::update;
use super::view::test_support::screen;
use crate::control::Request;

fn model() -> Model {
    Model::new(Theme::new(Palette::Indexed256), false)
}

fn key(c: char) -> Msg {
    Msg::Key(KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE))
}

fn enter() -> Msg {
    Msg::Key(KeyEvent::new(KeyCode::Enter, KeyModifiers::NONE))
}

fn status(v: serde_json::Value, now_s: f64) -> Msg {
    Msg::Status {
        status: Box::new(RecorderStatus::from_json(&v).unwrap()),
        now_s,
    }
}

fn two_scanners() -> serde_json::Value {
    json!({"type":"status","recording":true,"run":"/runs/a.mcap","sensors":[
        {"name":"lms111","kind":"lms111","state":"streaming","rate_hz":50.0,"configured_rate_hz":50.0,"lost":0,
         "lms":{"frequency_hz":50.0,"resolution_deg":0.5}},
        {"name":"lms400","kind":"lms400","state":"streaming","rate_hz":500.0,"configured_rate_hz":500.0,"lost":3,
         "lms":{"frequency_hz":500.0,"resolution_deg":0.3636}}]})
}

fn full(m: &Model) -> String {
    screen(80, 24, |m, f| f.render_widget(m, f.area()), m)
}

#[test]
fn settings_keys_prepare_validate_and_send_a_reconfigure() {
    let mut m = model();
    assert_eq!(update(&mut m, status(two_scanners(), 0.0)), None);
    assert_eq!(update(&mut m, key('f')), None);
    assert_eq!(update(&mut m, key('r')), None);
    let cmd = update(&mut m, enter());
    assert_eq!(
        cmd,
        Some(Cmd::Send {
            request: Request::Reconfigure {
                scanner: "lms111".into(),
                frequency_hz: 25.0,
                resolution_deg: 0.25
            },
            what: Answered::Settings
        })
    );
    // The LMS111 has no 25 Hz at 0.5°: refused before anything is sent.
    update(&mut m, key('f'));
    let cmd = update(&mut m, enter());
    assert_eq!(cmd, None);
    assert!(
        matches!(m.settings_answer, Some(Err(_))),
        "{:?}",
        m.settings_answer
    );
    // The device's answer is shown.
    update(
        &mut m,
        Msg::Answer {
            what: Answered::Settings,
            result: Ok("lms111: 25 Hz, 0.25°".into()),
        },
    );
    assert!(full(&m).contains("lms111: 25 Hz, 0.25°"));
}

#[test]
fn structure_keys_open_and_close_and_notes_are_typed() {
    let mut m = model();
    let label = |c: Option<Cmd>| match c {
        Some(Cmd::Send {
            request: Request::Event { label, text, .. },
            ..
        }) => (label, text),
        other => panic!("{other:?}"),
    };
    assert_eq!(
        label(update(&mut m, key('b'))).0.as_deref(),
        Some("bridge_start")
    );
    assert_eq!(
        label(update(&mut m, key('t'))).0.as_deref(),
        Some("tunnel_start")
    );
    assert_eq!(
        label(update(&mut m, key('b'))).0.as_deref(),
        Some("bridge_end")
    );
    assert_eq!(
        label(update(&mut m, key('g'))).0.as_deref(),
        Some("barrier_start")
    );
    assert_eq!(
        label(update(&mut m, key('l'))).0.as_deref(),
        Some("lane_change")
    );
    assert_eq!(update(&mut m, key('n')), None);
    for c in "km 12 pothole".chars() {
        assert_eq!(update(&mut m, key(c)), None, "typing {c} sends nothing");
    }
    let (l, t) = label(update(&mut m, enter()));
    assert_eq!(
        (l.as_deref(), t.as_deref()),
        (Some("note"), Some("km 12 pothole"))
    );
    assert_eq!(update(&mut m, key('q')), Some(Cmd::Quit));
}

#[test]
fn low_bandwidth_lowers_the_subscription_rate() {
    let mut m = model();
    assert_eq!(
        update(&mut m, key('L')),
        Some(Cmd::Resubscribe { rate_hz: 1.0 })
    );
    assert!(m.low_bandwidth);
    assert_eq!(
        update(&mut m, key('L')),
        Some(Cmd::Resubscribe { rate_hz: 5.0 })
    );
    // Slow output offers it once.
    update(
        &mut m,
        Msg::Tick {
            draw_ms: 400.0,
            now_s: 1.0,
        },
    );
    update(
        &mut m,
        Msg::Tick {
            draw_ms: 400.0,
            now_s: 2.0,
        },
    );
    assert_eq!(m.log.iter().filter(|l| l.contains("press L")).count(), 1);
}

#[test]
fn help_overlay_lists_every_key() {
    let mut m = model();
    update(&mut m, key('?'));
    let s = full(&m);
    for (k, d) in super::keys::HELP {
        assert!(s.contains(d), "help lacks {k}: {d}\n{s}");
    }
}

#[test]
fn data_rate_and_time_left_follow_the_file() {
    let mut m = model();
    let mut v = two_scanners();
    v["free_disk_bytes"] = json!(3_600_000_000u64);
    for (i, b) in [0u64, 1_000_000, 2_000_000].iter().enumerate() {
        v["file_bytes"] = json!(b);
        update(&mut m, status(v.clone(), i as f64));
    }
    assert_eq!(m.data_rate_bps(), Some(1_000_000.0));
    assert_eq!(m.time_left_s(), Some(3600.0));
    assert!(full(&m).contains("left 1 h"), "{}", full(&m));
}

/// The alarm banner from the recorder's live monitor on the emulator's World: a status with
/// the live view after each LMS111 scan, as the subscription would deliver it.
fn banner_frames_over(fade: f64) -> (usize, String) {
    let mut m = model();
    let mut banners = 0;
    let mut last_banner = String::new();
    let mut count = 0u64;
    let mut n = 0;
    crate::record::live_tests::drive(
        &crate::record::live_tests::scene(fade),
        6.0,
        |live, hit, _| {
            n += 1;
            if let Some(hit) = hit {
                count += 1;
                live.alarmed(crate::record::live::LiveAlarm {
                    count,
                    hit,
                    latency_ms: 0.0,
                    chainage_m: Some(40.0),
                    lat_deg: Some(-33.8696),
                    lon_deg: Some(151.21),
                    utc_ns: 0,
                });
            }
            if n % 10 != 0 && hit.is_none() {
                return;
            }
            let mut v = two_scanners();
            v["live"] = serde_json::to_value(live.view()).unwrap();
            let cmd = update(&mut m, status(v, n as f64 / 50.0));
            if hit.is_some() {
                assert_eq!(cmd, Some(Cmd::Bell), "a new alarm rings the bell");
            }
            update(
                &mut m,
                Msg::Tick {
                    draw_ms: 1.0,
                    now_s: n as f64 / 50.0,
                },
            );
            let s = full(&m);
            if let Some(line) = s.lines().find(|l| l.contains("MARKER FADE")) {
                banners += 1;
                last_banner = line.to_owned();
            }
        },
    );
    (banners, last_banner)
}

#[test]
fn banner_over_a_worn_marking_and_not_over_a_fresh_one() {
    let (worn, line) = banner_frames_over(0.85);
    assert!(worn > 0, "no banner over the worn marking");
    assert!(
        line.contains("ch 40 m") && line.contains("-33.869600"),
        "{line}"
    );
    let (fresh, line) = banner_frames_over(0.0);
    assert_eq!(fresh, 0, "banner over fresh paint: {line}");
}

#[test]
fn every_panel_fits_80_by_24_with_16_colours() {
    let mut m = Model::new(Theme::new(Palette::Ansi16), false);
    update(&mut m, status(two_scanners(), 0.0));
    let s = full(&m);
    for title in [
        "Sensors",
        "Navigation",
        "Cross-section",
        "LMS settings",
        "Scan spacing",
        "Recording",
        "Events",
    ] {
        assert!(s.contains(title), "no {title} at 80×24:\n{s}");
    }
    assert!(s.contains("LMS400") && s.contains("500/500"), "{s}");
}

#[test]
fn the_sensor_list_shows_a_cameras_frame_rate_and_drops() {
    let mut m = model();
    let v = json!({"type":"status","recording":true,"run":"/runs/a.mcap","sensors":[
        {"name":"lms111","kind":"lms111","state":"streaming","rate_hz":50.0,"configured_rate_hz":50.0,"lost":0},
        {"name":"camera","kind":"camera","state":"streaming","rate_hz":9.0,"configured_rate_hz":10.0,"lost":7,
         "camera":{"dropped":6,"unwritten":1,"bad_frames":0}}]});
    update(&mut m, status(v, 0.0));
    let s = screen(100, 30, |m, f| f.render_widget(m, f.area()), &m);
    let row = s
        .lines()
        .find(|l| l.contains("CAMERA"))
        .unwrap_or_else(|| panic!("no camera row:\n{s}"));
    assert!(
        row.contains("streaming") && row.contains("9/10") && row.contains(" 7 "),
        "{row}"
    );
}
