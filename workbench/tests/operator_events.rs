//! Operator events in a run: the emulator's run of the pedestrian-bridge scene, copied
//! through the recorder's writer with operator marks injected at times taken from the
//! emulator's truth trajectory (where the vehicle was at the chosen chainages). Checked: the
//! survey reads the events at the times and chainages written; the marked bridge is
//! reported with the operator's kind and name, where the truth puts it; a marked span
//! without a structure is reported as marked, not measured; with the overhead echoes
//! thinned below what the detector needs, the mark still yields the bridge, located by its
//! echoes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use roadscan::run::schema::{Event, EventKind, EVENTS_TOPIC};
use roadscan::run::writer::{ChannelSpec, Envelope, RunSpec, RunWriter};
use roadscan::run::{read_run, RunItem};
use roadscan::sim::{Scene, SimSettings, World};
use roadscan_workbench::calibration::CalibrationChoice;
use roadscan_workbench::clearance::clearance;
use roadscan_workbench::clearance::structures::Kind;
use roadscan_workbench::survey::{collect_run, Survey};
use serde_json::Value;

const SCENE: &str = "pedestrian-bridge.toml";
const BRIDGE_NAME: &str = "Southern Cross Drive footbridge";

/// `(chainage m, label, text)` of the marks written: the bridge (truth 90–105.98 m) marked a
/// little late at both ends, a lane change, and a "tunnel" where the scene has none.
const MARKS: [(f64, &str, &str); 5] = [
    (50.0, "lane_change", "lane change"),
    (92.0, "bridge_start", BRIDGE_NAME),
    (104.0, "bridge_end", "bridge end"),
    (180.0, "tunnel_start", "tunnel start"),
    (200.0, "tunnel_end", "tunnel end"),
];

/// Log time at which the truth trajectory reaches `chainage_m`.
fn time_at(truth: &Value, chainage_m: f64) -> u64 {
    let traj = truth["trajectory"].as_array().unwrap();
    traj.iter()
        .find(|p| p["chainage_m"].as_f64().unwrap() >= chainage_m)
        .and_then(|p| p["t_ns"].as_u64())
        .unwrap()
}

/// Truth chainage at `t_ns` (linear between trajectory samples).
fn chainage_at(truth: &Value, t_ns: u64) -> f64 {
    let traj = truth["trajectory"].as_array().unwrap();
    let pts: Vec<(u64, f64)> = traj
        .iter()
        .map(|p| {
            (
                p["t_ns"].as_u64().unwrap(),
                p["chainage_m"].as_f64().unwrap(),
            )
        })
        .collect();
    let k = pts.partition_point(|p| p.0 <= t_ns).clamp(1, pts.len() - 1);
    let (a, b) = (pts[k - 1], pts[k]);
    a.1 + (t_ns - a.0) as f64 / (b.0 - a.0) as f64 * (b.1 - a.1)
}

/// Copies `src` to `dst` through the run writer, adding `events` (log time, event);
/// returns the log time of the first odometer line (where the run's chainage starts).
fn copy_with_events(src: &Path, dst: &Path, mut events: Vec<(u64, Event)>) -> u64 {
    let mut channels = Vec::new();
    let mut metadata = Vec::new();
    let mut messages: Vec<(String, u64, u64, Vec<u8>)> = Vec::new();
    read_run(src, |item| match item {
        RunItem::Channel(c) => channels.push(ChannelSpec {
            topic: c.topic.clone(),
            encoding: c.encoding.clone(),
            metadata: c.metadata.clone(),
        }),
        RunItem::Metadata { name, metadata: m } => metadata.push((name.to_owned(), m.clone())),
        RunItem::Message {
            channel,
            log_time_ns,
            publish_time_ns,
            data,
            ..
        } => messages.push((
            channel.topic.clone(),
            log_time_ns,
            publish_time_ns,
            data.to_vec(),
        )),
    })
    .unwrap();
    let writer = RunWriter::create(
        dst,
        RunSpec {
            channels,
            metadata,
            max_bytes: None,
            sync: false,
            clock_chunks: true,
        },
    )
    .unwrap();
    let tx = writer.sender();
    let ids: BTreeMap<String, _> = messages
        .iter()
        .map(|m| (m.0.clone(), writer.channel(&m.0).unwrap()))
        .collect();
    let first_odometer = messages.iter().find(|m| m.0 == "/odometer").map(|m| m.1);
    let ev = writer.channel(EVENTS_TOPIC).unwrap();
    events.sort_by_key(|e| e.0);
    let mut pending = events.into_iter().peekable();
    for (topic, log, publish, data) in messages {
        while let Some((t, e)) = pending.next_if(|(t, _)| *t <= log) {
            tx.record(Envelope {
                channel: ev,
                log_time_ns: t,
                publish_time_ns: t,
                data: serde_json::to_vec(&e).unwrap(),
            })
            .unwrap();
        }
        tx.record(Envelope {
            channel: ids[&topic],
            log_time_ns: log,
            publish_time_ns: publish,
            data,
        })
        .unwrap();
    }
    writer.finish().unwrap();
    first_odometer.unwrap()
}

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("roadscan-wb-events-{}-{name}", std::process::id()))
}

/// The scene's run with [`MARKS`], read back; the truth; the marks' log times; and the
/// truth chainage where the run's chainage starts (its first odometer line).
fn marked_survey(tag: &str) -> (Survey, Value, Vec<u64>, f64) {
    let scene_path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../samples/scenes")
        .join(SCENE);
    let scene = Scene::load(&scene_path).unwrap();
    let world = World::new(scene, &SimSettings::default(), 3).unwrap();
    let truth = serde_json::to_value(world.truth()).unwrap();
    let (plain, marked) = (
        tmp(&format!("{tag}-plain.mcap")),
        tmp(&format!("{tag}-marked.mcap")),
    );
    let _ = std::fs::remove_file(&plain);
    let _ = std::fs::remove_file(&marked);
    roadscan::sim::run_file::write_world(world, &plain, &scene_path).unwrap();
    let times: Vec<u64> = MARKS.iter().map(|m| time_at(&truth, m.0)).collect();
    let events = MARKS
        .iter()
        .zip(&times)
        .map(|(&(_, label, text), &t)| (t, Event::new(EventKind::Mark, text).label(label)))
        .collect();
    let t0 = copy_with_events(&plain, &marked, events);
    let survey = collect_run(&marked, &CalibrationChoice::default()).unwrap();
    let _ = std::fs::remove_file(&plain);
    let _ = std::fs::remove_file(&marked);
    let origin = chainage_at(&truth, t0);
    (survey, truth, times, origin)
}

#[test]
fn operator_marks_name_the_bridge_and_an_empty_mark_is_not_measured() {
    let (survey, truth, times, origin) = marked_survey("named");
    // The events as written: times exact, chainage where the truth had the vehicle.
    let marks: Vec<_> = survey
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Mark)
        .collect();
    assert_eq!(marks.len(), MARKS.len(), "{:?}", survey.events);
    for ((m, &t), &(_, label, text)) in marks.iter().zip(&times).zip(&MARKS) {
        assert_eq!(
            (m.t_ns, m.label.as_deref(), m.text.as_str()),
            (t, Some(label), text)
        );
        let want = chainage_at(&truth, t) - origin;
        let got = m.chainage_m.unwrap();
        assert!(
            (got - want).abs() < 0.5,
            "{label}: chainage {got} vs truth {want}"
        );
    }
    let result = clearance(&survey, None);
    assert_eq!(result.len(), 2, "{result:#?}");
    let bridge = &result[0];
    assert_eq!(bridge.name, BRIDGE_NAME);
    assert_eq!(bridge.kind, Kind::Bridge);
    assert!(bridge.marked && bridge.measured);
    let t_from = truth["structures"][0]["from_m"].as_f64().unwrap() - origin;
    assert!(
        (bridge.from_m - t_from).abs() < 0.5,
        "entrance {} vs truth {t_from}",
        bridge.from_m
    );
    assert_eq!(
        bridge.lanes.len(),
        truth["structures"][0]["lanes"].as_array().unwrap().len()
    );
    let empty = &result[1];
    assert_eq!(empty.kind, Kind::Tunnel);
    assert!(empty.marked && !empty.measured && empty.lanes.is_empty());
    let (t0, t1) = (
        chainage_at(&truth, times[3]) - origin,
        chainage_at(&truth, times[4]) - origin,
    );
    assert!(
        (empty.from_m - t0).abs() < 0.5 && (empty.from_m + empty.length_m - t1).abs() < 0.5,
        "marked span {} + {} vs written {t0}–{t1}",
        empty.from_m,
        empty.length_m
    );
}

#[test]
fn a_marked_bridge_with_sparse_echoes_is_still_reported() {
    let (mut survey, truth, _, origin) = marked_survey("sparse");
    // Thin the LMS111's overhead echoes to two per scan over the lanes (truth: 0.3–7.3 m
    // from the left border): below the detector's three.
    for s in &mut survey.sections {
        s.overhead.retain(|p| p.y_m < 0.0 && p.y_m > -3.0);
        s.overhead.truncate(2);
    }
    let with_marks = clearance(&survey, None);
    let bridge = with_marks
        .iter()
        .find(|s| s.name == BRIDGE_NAME)
        .unwrap_or_else(|| panic!("{with_marks:#?}"));
    assert_eq!(bridge.kind, Kind::Bridge);
    assert!(bridge.marked);
    let t_from = truth["structures"][0]["from_m"].as_f64().unwrap() - origin;
    // Located by its sparse echoes, not by the (late) start mark at 92 m.
    assert!((bridge.from_m - t_from).abs() < 0.5, "{}", bridge.from_m);
    // Without the marks nothing over the road is dense enough to be a structure.
    survey.events.clear();
    assert!(clearance(&survey, None).is_empty());
}
