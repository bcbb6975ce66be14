//! The run live recording of an emulated scene would produce, written faster than real
//! time: the [`World`]'s wire bytes go through the same splitter, stamps and single writer
//! as `roadscan record`, with the simulated time as receive time, and the calibration the
//! emulator emulated (or the survey's) as the run's one `roadscan.calibration` record.
//!
//! It lives with the emulator: it needs the emulator and the recorder, and the product
//! (recorder, run reader, analyses) must not need the emulator.

use std::collections::BTreeMap;
use std::path::Path;

use super::camera::{CameraRig, CAMERA_NAME};
use super::sensors::lms::{Device, Ripple};
use super::settings::{ScannerSettings, SimSettings};
use super::world::SimSensor;
use super::World;
use crate::calibration::{
    Calibration, Gnss, Imu, Mount, Odometer, OdometerSource, RangeBiasTable, Scanner,
};
use crate::record::split::{Piece, Splitter};
use crate::run::schema::{
    self, Event, EventKind, Protocol, SensorKind, EVENTS_TOPIC, JSON_ENCODING, META_CALIBRATION,
    META_COUNTERS, META_ROUTE, META_SOFTWARE, META_SURVEY, OCTETS_ENCODING, TIMESYNC_TOPIC,
};
use crate::run::stamp;
use crate::run::writer::{ChannelSpec, Envelope, RunSpec, RunWriter, WriterError, WriterSummary};
use crate::sensors::gps::nmea::UtcDate;
use crate::survey::{LmsModel, SerialKind, SurveyFile};
use crate::timesync::{ClockTracker, Unwrapper};

/// What the run names the emulated sensors when no survey names them.
const EMULATOR_SURVEY_NAME: &str = "emulator (no survey)";

/// The sensors of `samples/survey.toml`, as the emulator presents them (default names).
const SENSORS: [(SimSensor, &str, SensorKind, Protocol, bool); 5] = [
    (
        SimSensor::Lms111,
        "lms111",
        SensorKind::Lms111,
        Protocol::ColaB,
        false,
    ),
    (
        SimSensor::Lms400,
        "lms400",
        SensorKind::Lms400,
        Protocol::ColaB,
        false,
    ),
    (SimSensor::Gps, "gps", SensorKind::Gps, Protocol::Nmea, true),
    (
        SimSensor::Imu,
        "imu",
        SensorKind::Imu,
        Protocol::Mtdata2,
        true,
    ),
    (
        SimSensor::Odometer,
        "odometer",
        SensorKind::Odometer,
        Protocol::CounterLine,
        true,
    ),
];
/// Simulated seconds between `/timesync` records (as live: once a second).
const TIMESYNC_EVERY_NS: u64 = 1_000_000_000;
/// LMDscandata's µs counter modulus.
const LMS_CLOCK_MODULUS_US: u64 = 1 << 32;

/// The emulated camera's frames reach the host this long after their exposure, ns (a
/// network camera's JPEG encoding and a 100 kB frame on 100 Mbit/s Ethernet: a few ms).
pub const CAMERA_LATENCY_NS: u64 = 8_000_000;
/// Rendered frames queued ahead of the writer (a frame is ~1.4 MB of RGB while in flight).
const CAMERA_QUEUE: usize = 2;

/// Range-bias table entries of the emulated units, degrees apart.
const BIAS_TABLE_STEP_DEG: f64 = 1.0;

/// The range bias an emulated unit has (its ripple after `noise_scale`), tabulated over its
/// field as `roadscan-workbench calibrate` would measure it with a perfect reference.
fn emulated_range_bias(device: Device, s: &ScannerSettings, noise_scale: f64) -> RangeBiasTable {
    let ripple = Ripple::of_unit(device, s.systematic_mm);
    let n = ((s.stop_deg - s.start_deg) / BIAS_TABLE_STEP_DEG)
        .floor()
        .max(0.0) as usize;
    let n = n.min(crate::calibration::MAX_RANGE_BIAS_ENTRIES - 1);
    let angles_deg: Vec<f64> = (0..=n)
        .map(|i| s.start_deg + i as f64 * BIAS_TABLE_STEP_DEG)
        .collect();
    let bias_mm = angles_deg
        .iter()
        .map(|&a| noise_scale * ripple.at_m(a) * 1000.0)
        .collect();
    RangeBiasTable {
        angles_deg,
        bias_mm,
    }
}

/// The scanner the emulator emulates for `model`: its mount and its unit's range bias.
fn emulated_scanner(settings: &SimSettings, model: LmsModel) -> Scanner {
    let (device, s) = match model {
        LmsModel::Lms111 => (Device::Lms111, &settings.lms111),
        LmsModel::Lms400 => (Device::Lms400, &settings.lms400),
    };
    Scanner {
        model,
        mount: Some(emulated_mount(s)),
        range_bias: Some(emulated_range_bias(device, s, settings.noise_scale)),
    }
}

/// Where the emulated scanner sits (the emulator models the cross-section: x, pitch, yaw 0).
pub fn emulated_mount(s: &ScannerSettings) -> Mount {
    Mount {
        y_m: s.y_m,
        z_m: s.z_m,
        roll_deg: s.roll_deg,
        ..Mount::default()
    }
}

/// The calibration the emulator emulates with `settings`, its sensors named as in
/// `samples/survey.toml`: the scanners' mounts and range bias, the odometer's nominal scale
/// (its emulated scale error is left for a calibration to find).
pub fn emulated_calibration(settings: &SimSettings) -> Calibration {
    let mut cal = Calibration::default();
    for (name, model, enabled) in [
        ("lms111", LmsModel::Lms111, settings.lms111.enabled),
        ("lms400", LmsModel::Lms400, settings.lms400.enabled),
    ] {
        if enabled {
            cal.scanners
                .insert(name.to_owned(), emulated_scanner(settings, model));
        }
    }
    // The emulated IMU and GPS sense the trajectory's own point (the vehicle frame's origin,
    // `sim::vehicle`), the IMU's axes those of the vehicle: no lever arm, no rotation.
    if settings.imu.enabled {
        cal.imu = Some(Imu {
            sensor: "imu".into(),
            mount: Mount::default(),
        });
    }
    if settings.gps.enabled {
        cal.gnss = Some(Gnss {
            sensor: "gps".into(),
            antenna_x_m: 0.0,
            antenna_y_m: 0.0,
            antenna_z_m: 0.0,
        });
    }
    if settings.odometer.enabled {
        cal.odometer = Some(Odometer {
            sensor: "odometer".into(),
            source: Some(OdometerSource::CounterLine),
            ticks_per_m: settings.odometer.ticks_per_m,
        });
    }
    cal
}

/// `survey`'s calibration over what was emulated: its mounts and scales as it gives them (the
/// run records the survey's), the emulated unit's range bias and mount where it gives none, an
/// emulated sensor it does not list under its default name.
fn survey_calibration(survey: &SurveyFile, settings: &SimSettings) -> Calibration {
    let mut cal = survey.calibration.clone();
    for (model, enabled) in [
        (LmsModel::Lms111, settings.lms111.enabled),
        (LmsModel::Lms400, settings.lms400.enabled),
    ] {
        if !enabled {
            continue;
        }
        let emulated = emulated_scanner(settings, model);
        let name = survey
            .survey
            .lms
            .iter()
            .find(|l| l.model == model)
            .map_or_else(|| model.name().to_owned(), |l| l.name.clone());
        let s = cal.scanners.entry(name).or_insert(Scanner {
            model,
            mount: None,
            range_bias: None,
        });
        s.mount = s.mount.or(emulated.mount);
        if s.range_bias.is_none() {
            s.range_bias = emulated.range_bias;
        }
    }
    if cal.odometer.is_none() {
        cal.odometer = emulated_calibration(settings).odometer;
    }
    cal
}

/// Writes the whole route of `world` to `out` (never an existing file), its calibration the
/// one emulated ([`emulated_calibration`]), its sensors named as in `samples/survey.toml`.
pub fn write_world(
    world: World,
    out: &Path,
    scene_path: &Path,
) -> Result<WriterSummary, WriterError> {
    let calibration = emulated_calibration(&world.model().settings);
    let names = SENSORS.map(|s| s.1.to_owned());
    write_run(
        world,
        out,
        scene_path,
        EMULATOR_SURVEY_NAME,
        &names,
        &calibration,
        CAMERA_NAME,
    )
}

/// [`write_world`] as recorded with `survey`: its sensor names (the first of each model or
/// kind) and its calibration (with the emulated range bias where it gives none).
pub fn write_world_with_survey(
    world: World,
    out: &Path,
    scene_path: &Path,
    survey: &SurveyFile,
) -> Result<WriterSummary, WriterError> {
    let calibration = survey_calibration(survey, &world.model().settings);
    let s = &survey.survey;
    let names = SENSORS.map(|(sensor, default, ..)| {
        let lms = |m: LmsModel| s.lms.iter().find(|l| l.model == m).map(|l| l.name.clone());
        let serial = |k: SerialKind| {
            s.serial
                .iter()
                .find(|c| c.kind == k)
                .map(|c| c.name.clone())
        };
        match sensor {
            SimSensor::Lms111 => lms(LmsModel::Lms111),
            SimSensor::Lms400 => lms(LmsModel::Lms400),
            SimSensor::Gps => serial(SerialKind::Gps),
            SimSensor::Imu => serial(SerialKind::Imu),
            SimSensor::Odometer => serial(SerialKind::Odometer),
        }
        .unwrap_or_else(|| default.to_owned())
    });
    let name = survey.path.display().to_string();
    // The survey's camera (its first calibrated one) records the emulated frames.
    let camera = survey
        .calibration
        .cameras
        .keys()
        .next()
        .map_or(CAMERA_NAME, String::as_str);
    write_run(world, out, scene_path, &name, &names, &calibration, camera)
}

/// The run's `roadscan.route`: the scene's name, and as the crew's lane setting the lane the
/// emulated vehicle drives and the lane count where it starts (what a crew would type into
/// `[run] vehicle_lane` / `lanes`; their input, not the truth), and the road's left
/// shoulder where it starts (its layout, as a crew takes it from the road's drawings).
fn route_metadata(scene: &crate::sim::Scene) -> BTreeMap<String, String> {
    let mut route = BTreeMap::from([("name".to_owned(), scene.name.clone())]);
    let setting = crate::survey::LaneSetting {
        vehicle_lane: Some(scene.vehicle.lane),
        lanes: Some(scene.section_at(0.0).lanes),
    };
    route.extend(setting.to_metadata());
    route.insert(
        crate::survey::ROUTE_LEFT_SHOULDER.to_owned(),
        scene.section_at(0.0).left_shoulder_m.to_string(),
    );
    route
}

fn write_run(
    mut world: World,
    out: &Path,
    scene_path: &Path,
    survey_name: &str,
    names: &[String; SENSORS.len()],
    calibration: &Calibration,
    camera_name: &str,
) -> Result<WriterSummary, WriterError> {
    let mut channels = Vec::new();
    let cfg = world.model().settings;
    let camera = CameraRig::of_scene(world.model());
    let mut calibration = calibration.clone();
    let calibration = &mut calibration;
    if let Some(rig) = &camera {
        calibration
            .cameras
            .entry(camera_name.to_owned())
            .or_insert_with(|| rig.spec().calibration());
        let mut metadata = schema::sensor_channel_metadata(
            SensorKind::Camera,
            Protocol::Jpeg,
            "emulator",
            Some(rig.spec().rate_hz),
        );
        metadata.insert("width_px".into(), rig.spec().width_px.to_string());
        metadata.insert("height_px".into(), rig.spec().height_px.to_string());
        channels.push(ChannelSpec {
            topic: schema::sensor_topic(camera_name),
            encoding: Protocol::Jpeg.encoding().into(),
            metadata,
        });
    }
    for ((sensor, _, kind, protocol, serial), name) in SENSORS.into_iter().zip(names) {
        let rate_hz = match sensor {
            SimSensor::Lms111 => cfg.lms111.rate_hz,
            SimSensor::Lms400 => cfg.lms400.rate_hz,
            SimSensor::Gps => cfg.gps.rate_hz,
            SimSensor::Imu => cfg.imu.rate_hz,
            SimSensor::Odometer => cfg.odometer.line_rate_hz,
        };
        channels.push(ChannelSpec {
            topic: schema::sensor_topic(name),
            encoding: protocol.encoding().into(),
            metadata: schema::sensor_channel_metadata(kind, protocol, "emulator", Some(rate_hz)),
        });
        if serial {
            channels.push(ChannelSpec {
                topic: schema::unframed_topic(name),
                encoding: OCTETS_ENCODING.into(),
                metadata: BTreeMap::new(),
            });
        }
    }
    for topic in [EVENTS_TOPIC, TIMESYNC_TOPIC] {
        channels.push(ChannelSpec {
            topic: topic.into(),
            encoding: JSON_ENCODING.into(),
            metadata: BTreeMap::new(),
        });
    }
    let one = |k: &str, v: String| BTreeMap::from([(k.to_owned(), v)]);
    let scene_text = std::fs::read_to_string(scene_path).unwrap_or_default();
    let mut survey = one("scene", scene_path.display().to_string());
    survey.insert("scene_toml".into(), scene_text);
    survey.insert("path".into(), survey_name.to_owned());
    let spec = RunSpec {
        channels,
        metadata: vec![
            (META_SURVEY.into(), survey),
            (META_CALIBRATION.into(), calibration.to_metadata()),
            (
                META_SOFTWARE.into(),
                BTreeMap::from([
                    ("name".to_owned(), "roadscan sim".to_owned()),
                    ("version".to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
                    ("profile".to_owned(), schema::PROFILE.to_owned()),
                ]),
            ),
            (META_ROUTE.into(), route_metadata(&world.model().scene)),
        ],
        max_bytes: None,
        sync: false,
        // Written whole: chunks by the data alone, so a seed gives the same bytes.
        clock_chunks: false,
    };
    let writer = RunWriter::create(out, spec)?;
    let tx = writer.sender();
    let ids: Vec<_> = SENSORS
        .iter()
        .zip(names)
        .map(|((_, _, _, _, serial), name)| {
            let raw = writer.channel(&schema::sensor_topic(name))?;
            let junk = if *serial {
                Some(writer.channel(&schema::unframed_topic(name))?)
            } else {
                None
            };
            Ok((raw, junk))
        })
        .collect::<Result<_, WriterError>>()?;
    let events = writer.channel(EVENTS_TOPIC)?;
    let timesync = writer.channel(TIMESYNC_TOPIC)?;
    let camera_channel = match &camera {
        Some(_) => Some(writer.channel(&schema::sensor_topic(camera_name))?),
        None => None,
    };
    let mut splitters: Vec<Splitter> = SENSORS.iter().map(|s| Splitter::new(s.3)).collect();
    let mut trackers: Vec<ClockTracker> = names.iter().map(|n| ClockTracker::new(n)).collect();
    let mut date: Option<UtcDate> = None;
    let mut lms_clock = Unwrapper::default();
    let mut next_sync_ns = None::<u64>;
    let json = |t: u64, v: &serde_json::Value, ch| Envelope {
        channel: ch,
        log_time_ns: t,
        publish_time_ns: t,
        data: serde_json::to_vec(v).unwrap_or_default(),
    };
    let mut frames = camera
        .zip(camera_channel)
        .map(|(rig, ch)| CameraFeed::start(rig, ch, camera_name, world.model().t0_ns, out));
    let mut first = true;
    while let Some(msg) = world.next() {
        let t = msg.t_ns;
        if let Some(f) = frames.as_mut() {
            f.record_until(t, &tx)?;
        }
        if first {
            let e = Event::new(EventKind::RunStart, "emulated run");
            tx.record(json(
                t,
                &serde_json::to_value(&e).unwrap_or_default(),
                events,
            ))?;
            first = false;
        }
        let Some(i) = SENSORS.iter().position(|s| s.0 == msg.sensor) else {
            continue;
        };
        let Some(&(raw, junk)) = ids.get(i) else {
            continue;
        };
        let pieces = match SENSORS.get(i) {
            Some((_, _, _, _, true)) => splitters
                .get_mut(i)
                .map_or(Vec::new(), |s| s.push(&msg.bytes)),
            _ => vec![Piece::Frame(msg.bytes)],
        };
        for piece in pieces {
            match piece {
                Piece::Frame(bytes) => {
                    let sensor_ns = match msg.sensor {
                        SimSensor::Lms111 | SimSensor::Lms400 => stamp::lms(&bytes)
                            .sensor_clock_ns
                            .map(|ns| lms_clock.unwrap(ns / 1000, LMS_CLOCK_MODULUS_US) * 1000),
                        SimSensor::Imu => stamp::mtdata2(&bytes).sensor_clock_ns,
                        _ if bytes.starts_with(&[0xB5, 0x62]) => stamp::ubx(&bytes).sensor_clock_ns,
                        _ => {
                            let s = stamp::nmea_line(&bytes, &mut date);
                            s.utc_ns.or(s.sensor_clock_ns)
                        }
                    };
                    if let (Some(ns), Some(tr)) = (sensor_ns, trackers.get_mut(i)) {
                        tr.add(i128::from(ns), i128::from(t));
                    }
                    tx.record(Envelope {
                        channel: raw,
                        log_time_ns: t,
                        publish_time_ns: sensor_ns.unwrap_or(t),
                        data: bytes,
                    })?;
                }
                Piece::Unframed(bytes) => {
                    if let Some(junk) = junk {
                        tx.record(Envelope {
                            channel: junk,
                            log_time_ns: t,
                            publish_time_ns: t,
                            data: bytes,
                        })?;
                    }
                }
            }
        }
        let due = *next_sync_ns.get_or_insert(t + TIMESYNC_EVERY_NS);
        if t >= due {
            next_sync_ns = Some(due + TIMESYNC_EVERY_NS);
            for tr in trackers.iter().filter(|tr| tr.fit().is_some()) {
                let v = serde_json::to_value(tr.estimate(i128::from(t))).unwrap_or_default();
                tx.record(json(t, &v, timesync))?;
            }
        }
    }
    if let Some(mut f) = frames {
        f.record_until(u64::MAX, &tx)?;
        tx.metadata(META_COUNTERS, f.counters())?;
    }
    writer.finish()
}

/// The emulated camera's frames, rendered on a thread of their own ahead of the writer, in
/// exposure order.
struct CameraFeed {
    rx: std::sync::mpsc::Receiver<Result<Vec<u8>, crate::sim::camera::CameraError>>,
    channel: crate::run::writer::ChannelId,
    name: String,
    rate_hz: f64,
    t0_ns: u64,
    /// Frames recorded, and frames in the survey.
    next: u64,
    count: u64,
    bytes: u64,
    out: std::path::PathBuf,
}

impl CameraFeed {
    fn start(
        rig: CameraRig,
        channel: crate::run::writer::ChannelId,
        name: &str,
        t0_ns: u64,
        out: &Path,
    ) -> CameraFeed {
        // Two stages, so that encoding frame k overlaps rendering frame k + 1 (the renderer
        // spreads its rows over the cores, the encoder is sequential).
        let (tx, rx) = std::sync::mpsc::sync_channel(CAMERA_QUEUE);
        let (rgb_tx, rgb_rx) = std::sync::mpsc::sync_channel(CAMERA_QUEUE);
        let count = rig.frame_count();
        let rate_hz = rig.spec().rate_hz;
        let encoder = rig.clone();
        std::thread::spawn(move || {
            for k in 0..count {
                let t_s = rig.frame_time_ns(k) as f64 * 1e-9;
                // The encoder stopped (the writer did): nothing more to render.
                if rgb_tx.send((t_s, rig.frame_rgb(t_s))).is_err() {
                    break;
                }
            }
        });
        std::thread::spawn(move || {
            for (t_s, rgb) in rgb_rx {
                let frame = rgb.and_then(|rgb| encoder.encode(t_s, &rgb));
                if tx.send(frame).is_err() {
                    break;
                }
            }
        });
        CameraFeed {
            rx,
            channel,
            name: name.to_owned(),
            rate_hz,
            t0_ns,
            next: 0,
            count,
            bytes: 0,
            out: out.to_path_buf(),
        }
    }

    /// Records every frame received by `t_ns` (log time = exposure + [`CAMERA_LATENCY_NS`]).
    fn record_until(
        &mut self,
        t_ns: u64,
        tx: &crate::run::writer::RunSender,
    ) -> Result<(), WriterError> {
        while self.next < self.count {
            let exposure_ns =
                self.t0_ns + crate::sim::camera::frame_time_ns(self.next, self.rate_hz);
            let log_ns = exposure_ns + CAMERA_LATENCY_NS;
            if log_ns > t_ns {
                break;
            }
            let fail = |reason: String| WriterError::Write {
                path: self.out.clone(),
                reason,
            };
            let jpeg = self
                .rx
                .recv()
                .map_err(|_| fail("the camera renderer stopped".into()))?
                .map_err(|e| fail(e.to_string()))?;
            self.bytes += jpeg.len() as u64;
            tx.record(Envelope {
                channel: self.channel,
                log_time_ns: log_ns,
                publish_time_ns: exposure_ns,
                data: jpeg,
            })?;
            self.next += 1;
        }
        Ok(())
    }

    /// The camera's entry of `roadscan.counters`, as the recorder writes its sensors'
    /// (`record::status::SensorStatus`): every frame recorded, none lost.
    fn counters(&self) -> BTreeMap<String, String> {
        let status = serde_json::json!({
            "name": self.name,
            "kind": SensorKind::Camera.name(),
            "source": "emulator",
            "rate_hz": self.rate_hz,
            "configured_rate_hz": self.rate_hz,
            "messages": self.next,
            "bytes": self.bytes,
            "lost": 0,
            "reconnects": 0,
            "unframed_bytes": 0,
            "last_age_s": null,
        });
        BTreeMap::from([(self.name.clone(), status.to_string())])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sample_surveys_mount_the_scanners_as_the_emulator_does() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let rough = SimSettings::load(&root.join("samples/sim-roughness.toml")).unwrap();
        for (survey, settings) in [
            ("samples/survey.toml", SimSettings::default()),
            ("samples/survey-roughness.toml", rough),
        ] {
            let f = SurveyFile::load(&root.join(survey)).unwrap();
            for (model, s) in [
                (LmsModel::Lms111, &settings.lms111),
                (LmsModel::Lms400, &settings.lms400),
            ] {
                let (_, m) = f.calibration.scanner_mount(model).unwrap();
                let e = emulated_mount(s);
                let same = |a: f64, b: f64| (a - b).abs() < 1e-9;
                assert!(
                    same(m.x_m, e.x_m)
                        && same(m.y_m, e.y_m)
                        && same(m.z_m, e.z_m)
                        && same(m.roll_deg, e.roll_deg)
                        && same(m.pitch_deg, e.pitch_deg)
                        && same(m.yaw_deg, e.yaw_deg),
                    "{survey} {model:?}: survey {m:?}, emulator {e:?}"
                );
            }
            assert_eq!(
                f.calibration.ticks_per_m(),
                Some(settings.odometer.ticks_per_m)
            );
            // A real vehicle's survey carries no emulated unit's range bias.
            assert!(f
                .calibration
                .scanners
                .values()
                .all(|s| s.range_bias.is_none()));
        }
        assert_eq!(
            SurveyFile::load(&root.join("samples/survey.toml"))
                .unwrap()
                .text,
            crate::survey::SAMPLE_SURVEY_TOML
        );
    }

    #[test]
    fn the_emulated_calibration_is_what_was_emulated() {
        let mut settings = SimSettings {
            noise_scale: 2.0,
            ..SimSettings::default()
        };
        settings.lms400.roll_deg = 180.0;
        let cal = emulated_calibration(&settings);
        let (name, m) = cal.scanner_mount(LmsModel::Lms400).unwrap();
        assert_eq!((name, m.roll_deg), ("lms400", 180.0));
        let t = cal.scanners["lms111"].range_bias.clone().unwrap();
        let ripple = Ripple::of_unit(Device::Lms111, settings.lms111.systematic_mm);
        for (a, b) in t.angles_deg.iter().zip(&t.bias_mm) {
            assert!((b - 2.0 * ripple.at_m(*a) * 1000.0).abs() < 1e-9);
        }
        assert_eq!(t.angles_deg.first(), Some(&settings.lms111.start_deg));
        assert_eq!(t.angles_deg.last(), Some(&settings.lms111.stop_deg));
        t.validate("lms111.range_bias").unwrap();
        // The IMU and GPS as emulated: at the trajectory's point, aligned.
        assert_eq!(cal.imu.as_ref().map(|i| &i.mount), Some(&Mount::default()));
        let g = cal.gnss.as_ref().unwrap();
        assert_eq!(
            (g.antenna_x_m, g.antenna_y_m, g.antenna_z_m),
            (0.0, 0.0, 0.0)
        );
        settings.imu.enabled = false;
        settings.gps.enabled = false;
        let cal = emulated_calibration(&settings);
        assert!(cal.imu.is_none() && cal.gnss.is_none());
    }
}
