//! The emulated scanner's behaviour: each request answered as the device answers it, and the
//! scan telegrams of a streaming session. Sans-I/O: bytes in, bytes out, the clock passed in.
//!
//! Rules followed (reference sheet sections in brackets):
//! * login: `SetAccessMode` with the model's level and hash, else `sAN SetAccessMode 0` [§5];
//! * configuration needs that login: methods answer `sFA 1` (method access denied), variable
//!   writes `sFA A` (variable write access denied) [§6];
//! * `mLMPsetscancfg` validates against the model's table and answers its status code
//!   (1 frequency, 2 resolution, 3 both, 4 area, 5 other) with the requested values [§4, §7];
//! * unknown methods `sFA 2`, unknown variables `sFA 3`, unknown events `sFA F` [§6];
//! * the LMS400 answers methods with `sMA <name>` then `sAN <name> …` and speaks ASCII
//!   arguments inside CoLa-B frames; its scans are legacy measurement frames [§8];
//! * an LMS1xx pauses its output while logged in, until `Run` [§10].
//!
//! Answers go out in the dialect of the request. Streamed scans go out in the dialect chosen
//! with `sWN EIHstCola` on this session, else that of the last request.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use super::config::ScannerConfig;
use super::lms_state::{self, Device};
use super::lms_telegrams::{lmd_scan, lms400_scan};
use super::noise::Noise;
use super::pacing::{Pacer, Tick};
use super::slice::Slice;
use super::world_source::WorldSource;
use crate::sensors::lms::command::{CommandError, Request};
use crate::sensors::lms::config::ScanConfig;
use crate::sensors::lms::device::{validate_scan_config, Model};
use crate::sensors::lms::framing::{encode_frame_into, Dialect, Frame};
use crate::sensors::lms::header::{HeaderError, Kind};
use crate::sensors::lms::lms400::Lms400Format;
use crate::sensors::lms::scandata::{ScanSource, ANGLE_UNITS_PER_DEG, SCAN_FREQUENCY_UNITS_PER_HZ};
use crate::sensors::lms::sopas_error::SopasError;
use crate::sensors::lms::telegram::{DeviceState as StateCode, Reply, ScanConfigStatus};

/// Firmware string of the real LMS111 capture, trailing spaces included (reference §4).
pub const LMS111_FIRMWARE: &str = "V1.80.2  ";
/// Firmware string of the emulated LMS400 (emulator choice; no capture exists).
pub const LMS400_FIRMWARE: &str = "V1.20";
/// `DeviceIdent` names (type codes of the LMS111-10100 and LMS400-1000 datasheets).
pub const LMS111_IDENT: &str = "LMS111-10100";
pub const LMS400_IDENT: &str = "LMS400-1000";

/// One emulated scanner shared by all its connections.
#[derive(Debug)]
pub struct EmulatedLms {
    model: Model,
    device: Mutex<Device>,
}

impl EmulatedLms {
    /// A scanner powered on at `boot`, placed in `scene` as `config` says.
    pub fn new(config: &ScannerConfig, scene: Slice, seed: u64, boot: Instant) -> Self {
        let model = config.model.model();
        let noise = Noise::new(seed, config.noise_sigma_mm() / 1000.0);
        Self {
            model,
            device: Mutex::new(Device::new(model, config.mount(), scene, noise, boot)),
        }
    }

    /// A scanner powered on at `boot` on the simulated vehicle of `world`.
    pub fn in_world(config: &ScannerConfig, world: WorldSource, seed: u64, boot: Instant) -> Self {
        let lms = Self::new(config, Slice::default(), seed, boot);
        lms.lock().world = Some(world);
        lms
    }

    pub fn model(&self) -> Model {
        self.model
    }

    pub fn model_name(&self) -> &'static str {
        self.model.name()
    }

    /// A new connection's session.
    pub fn open_session(self: &Arc<Self>) -> Session {
        Session {
            lms: Arc::clone(self),
            last_dialect: Dialect::ColaB,
            chosen_dialect: None,
            stream: None,
            pacer: None,
            telegram_counter: 0,
        }
    }

    /// The device state (a poisoned lock still holds consistent plain data).
    fn lock(&self) -> MutexGuard<'_, Device> {
        self.device
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The current scan configuration (for tests and logs).
    pub fn scan_config(&self) -> ScanConfig {
        self.lock().state.scan
    }
}

/// What a session streams.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stream {
    /// `sEN LMDscandata 1`.
    Lmd,
    /// LMS400 `mLRreqdata <format>`.
    Lms400(Lms400Format),
}

/// One connection's view of the device.
#[derive(Debug)]
pub struct Session {
    lms: Arc<EmulatedLms>,
    last_dialect: Dialect,
    /// Set by `sWN EIHstCola` on this session.
    chosen_dialect: Option<Dialect>,
    stream: Option<Stream>,
    /// Running while scans are actually sent, with the frequency it was started for.
    pacer: Option<(Pacer, u32)>,
    /// +1 per scan telegram the session sends (or had to drop), wrapping at u16.
    telegram_counter: u16,
}

impl Session {
    /// Handles one received frame; appends the framed answers to `out`.
    pub fn handle_frame(&mut self, frame: &Frame, now: Instant, out: &mut Vec<u8>) {
        if frame.is_lms400_measurement() {
            return;
        }
        self.last_dialect = frame.dialect;
        let (request, args) = match self.decode(frame) {
            Ok(decoded) => decoded,
            Err(err) => {
                tracing::debug!(%err, "undecodable request");
                let code = match err {
                    CommandError::Header(HeaderError::UnknownKind { .. })
                    | CommandError::NotARequest { .. } => SopasError::UnknownColaCommand,
                    CommandError::Header(_) => SopasError::UnknownColaCommand,
                    CommandError::Value { .. } | CommandError::BadValue { .. } => {
                        SopasError::InvalidData
                    }
                };
                push(
                    out,
                    frame.dialect,
                    self.args_dialect(frame.dialect),
                    &Reply::Error(code),
                );
                return;
            }
        };
        tracing::debug!(?request, "request");
        let replies = self.dispatch(&request, now);
        for reply in &replies {
            push(out, frame.dialect, args, reply);
        }
        self.update_stream(now);
    }

    /// Argument dialect of answers: the LMS400 speaks ASCII arguments in any framing [§8].
    fn args_dialect(&self, framing: Dialect) -> Dialect {
        match self.lms.model {
            Model::Lms111 => framing,
            Model::Lms400 => Dialect::ColaA,
        }
    }

    /// Decodes a request: an LMS400 tries ASCII arguments first, then the frame's dialect.
    fn decode(&self, frame: &Frame) -> Result<(Request, Dialect), CommandError> {
        let primary = self.args_dialect(frame.dialect);
        match Request::decode(&frame.payload, primary) {
            Ok(r) => Ok((r, primary)),
            Err(err) if primary != frame.dialect => Request::decode(&frame.payload, frame.dialect)
                .map(|r| (r, frame.dialect))
                .map_err(|_| err),
            Err(err) => Err(err),
        }
    }

    fn dispatch(&mut self, request: &Request, now: Instant) -> Vec<Reply> {
        let model = self.lms.model;
        let lms = Arc::clone(&self.lms);
        let mut dev = lms.lock();
        let logged_in = dev.state.access_level >= dev.config_level();
        let (kind, name) = request.kind_and_name();
        let denied = || match kind {
            Kind::Write => Reply::Error(SopasError::VariableWriteAccessDenied),
            _ => Reply::Error(SopasError::MethodAccessDenied),
        };
        let unknown = || {
            Reply::Error(match kind {
                Kind::Read | Kind::Write => SopasError::UnknownVariable,
                Kind::Event => SopasError::UnknownEvent,
                _ => SopasError::UnknownMethod,
            })
        };
        let lms111 = model == Model::Lms111;
        let reply = match request {
            Request::SetAccessMode {
                level,
                password_hash,
            } => {
                let granted = dev.accepts_login(*level, *password_hash);
                if granted {
                    dev.state.access_level = *level;
                    dev.state.config_mode = lms111;
                }
                Reply::AccessMode { granted }
            }
            Request::Run => {
                dev.state.access_level = 0;
                dev.state.config_mode = false;
                Reply::Run { ok: true }
            }
            Request::ReadDeviceIdent => Reply::DeviceIdent {
                name: if lms111 { LMS111_IDENT } else { LMS400_IDENT }.to_owned(),
                version: if lms111 {
                    LMS111_FIRMWARE
                } else {
                    LMS400_FIRMWARE
                }
                .trim()
                .to_owned(),
            },
            Request::ReadFirmwareVersion => Reply::FirmwareVersion(
                if lms111 {
                    LMS111_FIRMWARE
                } else {
                    LMS400_FIRMWARE
                }
                .to_owned(),
            ),
            // The real LMS111 reports 0 (busy) during XD's configuration session [§4].
            Request::ReadDeviceState => Reply::DeviceState(if dev.state.config_mode {
                StateCode::Busy
            } else {
                StateCode::Ready
            }),
            Request::WriteEeprom if !logged_in => denied(),
            Request::WriteEeprom => {
                dev.state.eeprom_writes += 1;
                Reply::EepromWritten { ok: true }
            }
            Request::SetHostDialect(_) if !logged_in => denied(),
            Request::SetHostDialect(d) => {
                dev.state.host_cola_b = *d == Dialect::ColaB;
                self.chosen_dialect = Some(*d);
                Reply::HostDialectSet
            }
            // LMS1xx-only variables and methods.
            _ if !lms111 && is_lms1xx_only(request) => unknown(),
            Request::SetScanConfig(_)
            | Request::WriteScanDataConfig(_)
            | Request::WriteOutputRange(_)
            | Request::StartMeasurement
            | Request::StopMeasurement
                if !logged_in =>
            {
                denied()
            }
            Request::SetScanConfig(cfg) => {
                let status = scan_config_status(model, cfg);
                if status == ScanConfigStatus::Ok {
                    dev.apply_scan(*cfg, now);
                }
                Reply::ScanConfigSet {
                    status,
                    config: *cfg,
                }
            }
            Request::ReadScanConfig => Reply::ScanConfig(dev.state.scan),
            Request::ReadScanDataConfig => Reply::ScanDataConfig(dev.state.content),
            Request::WriteScanDataConfig(cfg) => {
                dev.state.content = *cfg;
                Reply::ScanDataConfigWritten
            }
            Request::ReadOutputRange => Reply::OutputRange(dev.state.output),
            Request::WriteOutputRange(range)
                if range.start_angle_1e4deg > range.stop_angle_1e4deg =>
            {
                Reply::Error(SopasError::LocalConditionFailed)
            }
            Request::WriteOutputRange(range) => {
                dev.state.output = *range;
                Reply::OutputRangeWritten
            }
            Request::StartMeasurement => {
                dev.state.measuring = true;
                Reply::MeasurementStarted { status: 0 }
            }
            Request::StopMeasurement => {
                dev.state.measuring = false;
                Reply::MeasurementStopped { status: 0 }
            }
            Request::SubscribeScanData { enabled } => {
                self.stream = enabled.then_some(Stream::Lmd);
                Reply::ScanDataSubscription { enabled: *enabled }
            }
            Request::PollScan => {
                let beams = dev.measure(now);
                let counter = self.next_counter(0);
                let scan = lmd_scan(&dev, &beams, counter, now, now);
                Reply::Scan {
                    source: ScanSource::Poll,
                    scan: Box::new(scan),
                }
            }
            // LMS400 legacy methods.
            _ if lms111 && is_lms400_only(request) => unknown(),
            Request::Lms400SetScanConfig { .. } if !logged_in => denied(),
            Request::Lms400SetScanConfig {
                frequency_hz,
                angular_step_deg,
                start_angle_deg,
                span_deg,
            } => {
                let cfg = ScanConfig {
                    scan_frequency_centihz: (frequency_hz * SCAN_FREQUENCY_UNITS_PER_HZ)
                        .round()
                        .max(0.0) as u32,
                    sectors: 1,
                    angular_step_1e4deg: (angular_step_deg * ANGLE_UNITS_PER_DEG).round().max(0.0)
                        as u32,
                    start_angle_1e4deg: (start_angle_deg * ANGLE_UNITS_PER_DEG).round() as i32,
                    stop_angle_1e4deg: ((start_angle_deg + span_deg) * ANGLE_UNITS_PER_DEG).round()
                        as i32,
                };
                let status = scan_config_status(model, &cfg);
                if status == ScanConfigStatus::Ok {
                    dev.apply_scan(cfg, now);
                }
                Reply::Lms400ScanConfigSet {
                    status: u32::from(status.code()),
                    frequency: dev.state.scan.scan_frequency_centihz,
                    resolution: dev.state.scan.angular_step_1e4deg,
                    quality: lms400_quality(lms_state::frequency_hz(&dev.state.scan)),
                }
            }
            Request::Lms400RequestData { format } => {
                self.stream = Some(Stream::Lms400(*format));
                Reply::Lms400DataRequested { status: 0 }
            }
            Request::Lms400StopData => {
                self.stream = None;
                Reply::Lms400DataStopped { status: 0 }
            }
            Request::Unknown { .. } => unknown(),
        };
        drop(dev);
        let accepted = !lms111 && kind == Kind::Method && !matches!(reply, Reply::Error(_));
        if accepted {
            vec![
                Reply::MethodAccepted {
                    name: name.to_owned(),
                },
                reply,
            ]
        } else {
            vec![reply]
        }
    }

    /// Advances the telegram counter past `skipped` dropped telegrams and one sent.
    fn next_counter(&mut self, skipped: u64) -> u16 {
        // Only the low 16 bits matter: the counter wraps at u16 (reference §3).
        self.telegram_counter = self
            .telegram_counter
            .wrapping_add((skipped & 0xFFFF) as u16);
        let counter = self.telegram_counter;
        self.telegram_counter = self.telegram_counter.wrapping_add(1);
        counter
    }

    /// Starts, restarts or stops the pacer after a change of subscription or configuration.
    fn update_stream(&mut self, now: Instant) {
        let (active, centihz) = {
            let dev = self.lms.lock();
            let running = dev.state.measuring
                && match self.stream {
                    Some(Stream::Lmd) => !dev.state.config_mode,
                    Some(Stream::Lms400(_)) => true,
                    None => false,
                };
            (running, dev.state.scan.scan_frequency_centihz)
        };
        match (&self.pacer, active) {
            (_, false) => self.pacer = None,
            (Some((_, f)), true) if *f == centihz => {}
            (_, true) => {
                let hz = f64::from(centihz) / SCAN_FREQUENCY_UNITS_PER_HZ;
                self.pacer = Some((Pacer::new(now, hz), centihz));
            }
        }
    }

    /// When the next scan is due, if the session streams.
    pub fn next_scan_due(&self) -> Option<Instant> {
        self.pacer.as_ref().map(|(p, _)| p.next_due())
    }

    /// Sends every scan due by `now` (appending framed telegrams to `out`).
    pub fn emit_due_scans(&mut self, now: Instant, out: &mut Vec<u8>) {
        // Another session may have logged in, stopped measuring or changed the frequency.
        self.update_stream(now);
        loop {
            let Some((pacer, _)) = self.pacer.as_mut() else {
                return;
            };
            let (Tick::Send(index), skipped) = pacer.tick(now) else {
                return;
            };
            let due = pacer.due(index);
            if skipped > 0 {
                tracing::warn!(skipped, "emulator fell behind; scans dropped");
            }
            self.emit_scan(index, skipped, due, now, out);
        }
    }

    fn emit_scan(
        &mut self,
        index: u64,
        skipped: u64,
        due: Instant,
        now: Instant,
        out: &mut Vec<u8>,
    ) {
        let lms = Arc::clone(&self.lms);
        let mut dev = lms.lock();
        let every = u64::from(dev.state.content.output_rate.max(1));
        if self.stream == Some(Stream::Lmd) && !index.is_multiple_of(every) {
            return;
        }
        let beams = dev.measure(due);
        match self.stream {
            Some(Stream::Lmd) => {
                let dialect = self.chosen_dialect.unwrap_or(self.last_dialect);
                let counter = self.next_counter(skipped);
                let scan = lmd_scan(&dev, &beams, counter, due, now);
                let reply = Reply::Scan {
                    source: ScanSource::Stream,
                    scan: Box::new(scan),
                };
                push(out, dialect, dialect, &reply);
            }
            Some(Stream::Lms400(format)) => {
                let counter = self.next_counter(skipped);
                let scan = lms400_scan(&dev, &beams, format, counter);
                // Measurement frames exist only CoLa-B framed [§8].
                push(
                    out,
                    Dialect::ColaB,
                    Dialect::ColaB,
                    &Reply::Lms400Scan(Box::new(scan)),
                );
            }
            None => {}
        }
    }
}

fn push(out: &mut Vec<u8>, framing: Dialect, args: Dialect, reply: &Reply) {
    encode_frame_into(framing, &reply.encode(args), out);
}

fn is_lms1xx_only(request: &Request) -> bool {
    matches!(
        request,
        Request::SetScanConfig(_)
            | Request::ReadScanConfig
            | Request::ReadScanDataConfig
            | Request::WriteScanDataConfig(_)
            | Request::ReadOutputRange
            | Request::WriteOutputRange(_)
            | Request::StartMeasurement
            | Request::StopMeasurement
            | Request::SubscribeScanData { .. }
            | Request::PollScan
    )
}

fn is_lms400_only(request: &Request) -> bool {
    matches!(
        request,
        Request::Lms400RequestData { .. }
            | Request::Lms400StopData
            | Request::Lms400SetScanConfig { .. }
    )
}

/// The `mLMPsetscancfg` status the model gives these settings (reference §4, §7): the
/// device table's verdict, and one sector only (the LMS111 has no multi-sector mode).
pub fn scan_config_status(model: Model, cfg: &ScanConfig) -> ScanConfigStatus {
    match validate_scan_config(model, cfg) {
        Ok(_) if cfg.sectors != 1 => ScanConfigStatus::ScanAreaError,
        Ok(_) => ScanConfigStatus::Ok,
        Err(err) => err.scan_config_status(),
    }
}

/// LMS400 measurement quality answered to `mSCsetscanconfig`, 5…10 (reference §8 gives the
/// range only): emulator choice, 10 at 200 Hz falling linearly to 5 at 500 Hz.
fn lms400_quality(frequency_hz: f64) -> u32 {
    (10.0 - 5.0 * (frequency_hz - 200.0) / 300.0)
        .round()
        .clamp(5.0, 10.0) as u32
}

#[cfg(test)]
#[path = "lms_device_tests.rs"]
mod tests;
