//! The scanner operations of [`LmsClient`]: login, identity, configuration, streaming, polls.
//!
//! Session orders follow the real ones (reference §9): LMS1xx as sick_scan_xd does it
//! (`SetAccessMode` → `mLMPsetscancfg` → `LMDscandatacfg` → `LMPoutputRange` → `LMCstartmeas`
//! → `Run` → `sEN LMDscandata 1`), LMS400 as Player does it (`SetAccessMode 4` →
//! `mSCsetscanconfig` → `mLRreqdata 20`).

use std::fmt;
use std::time::Duration;

use super::{check_settings, ClientError, ClientOptions, Link, Scan, ScanTelegram};
use crate::sensors::lms::command::Request;
use crate::sensors::lms::config::{OutputRange, ScanConfig, ScanDataConfig};
use crate::sensors::lms::device::{Model, ScanSettings};
use crate::sensors::lms::lms400::Lms400Format;
use crate::sensors::lms::scandata::{ANGLE_UNITS_PER_DEG, SCAN_FREQUENCY_UNITS_PER_HZ};
use crate::sensors::lms::telegram::{DeviceState, Reply, ScanConfigStatus};

/// The LMS400 receives its resolution with two decimals (`%+.2f`, reference §8), so a read
/// back may differ from the request by up to half of 0.01°.
const LMS400_STEP_TOLERANCE_DEG: f64 = 0.005 + 1e-9;

/// Who the device says it is; `None` where it did not say.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Identity {
    pub ident: Option<String>,
    pub firmware: Option<String>,
    pub device_state: Option<u8>,
}

/// The configuration as read from the device; `None` where the model has no such variable.
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceConfig {
    pub model: Model,
    /// LMS1xx `LMPscancfg`.
    pub scan: Option<ScanConfig>,
    /// LMS1xx `LMDscandatacfg`.
    pub content: Option<ScanDataConfig>,
    /// LMS1xx `LMPoutputRange`.
    pub output: Option<OutputRange>,
    /// LMS400: the geometry of a measurement frame (its only readable configuration).
    pub lms400_frame: Option<Lms400Geometry>,
}

/// Frequency and angles an LMS400 frame reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lms400Geometry {
    pub scan_frequency_hz: f64,
    pub start_angle_deg: f64,
    pub angular_step_deg: f64,
    pub points: usize,
}

impl DeviceConfig {
    /// Frequency (Hz) and angular step (°) in effect, from whichever record the model has.
    pub fn frequency_and_step(&self) -> Option<(f64, f64)> {
        if let Some(s) = &self.scan {
            return Some((
                f64::from(s.scan_frequency_centihz) / SCAN_FREQUENCY_UNITS_PER_HZ,
                f64::from(s.angular_step_1e4deg) / ANGLE_UNITS_PER_DEG,
            ));
        }
        self.lms400_frame
            .map(|g| (g.scan_frequency_hz, g.angular_step_deg))
    }
}

fn deg(units: i32) -> f64 {
    f64::from(units) / ANGLE_UNITS_PER_DEG
}

impl fmt::Display for DeviceConfig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "model:        {}", self.model)?;
        if let Some(s) = &self.scan {
            writeln!(
                f,
                "scan:         {} Hz, {}°, {}° … {}° ({} sector)",
                f64::from(s.scan_frequency_centihz) / SCAN_FREQUENCY_UNITS_PER_HZ,
                f64::from(s.angular_step_1e4deg) / ANGLE_UNITS_PER_DEG,
                deg(s.start_angle_1e4deg),
                deg(s.stop_angle_1e4deg),
                s.sectors
            )?;
        }
        if let Some(o) = &self.output {
            writeln!(
                f,
                "output range: {}° … {}° at {}°",
                deg(o.start_angle_1e4deg),
                deg(o.stop_angle_1e4deg),
                f64::from(o.angular_step_1e4deg) / ANGLE_UNITS_PER_DEG
            )?;
        }
        if let Some(c) = &self.content {
            writeln!(
                f,
                "content:      remission {} ({}-bit), time stamp {}, every {}. scan",
                if c.remission { "on" } else { "off" },
                if c.remission_16bit { 16 } else { 8 },
                if c.time { "on" } else { "off" },
                c.output_rate
            )?;
        }
        if let Some(g) = &self.lms400_frame {
            writeln!(
                f,
                "scan:         {} Hz, {}°, from {}°, {} points",
                g.scan_frequency_hz, g.angular_step_deg, g.start_angle_deg, g.points
            )?;
        }
        Ok(())
    }
}

/// What [`LmsClient::configure`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct Applied {
    /// The device's answer to the scan configuration, in words.
    pub answer: String,
    /// The configuration read back afterwards.
    pub read_back: DeviceConfig,
}

/// A connected scanner.
#[derive(Debug)]
pub struct LmsClient {
    pub(super) link: Link,
    pub(super) options: ClientOptions,
}

impl LmsClient {
    /// Connects (no bytes are sent yet).
    pub async fn connect(addr: &str, options: ClientOptions) -> Result<Self, ClientError> {
        let link = Link::connect(
            addr,
            options.dialect,
            options.args_dialect(),
            options.connect_timeout,
        )
        .await?;
        Ok(Self { link, options })
    }

    pub fn options(&self) -> &ClientOptions {
        &self.options
    }

    pub fn link(&self) -> &Link {
        &self.link
    }

    /// One request, its answer (after the answer timeout: [`ClientError::Timeout`]).
    pub async fn request(&mut self, request: &Request) -> Result<Reply, ClientError> {
        let timeout = self.options.answer_timeout;
        self.link
            .exchange(request, timeout)
            .await
            .map(|(_, reply)| reply)
    }

    fn unexpected(request: &Request, reply: &Reply) -> ClientError {
        let (kind, name) = request.kind_and_name();
        ClientError::BadAnswer {
            command: format!("{kind} {name}"),
            reason: format!("unexpected answer {reply:?}"),
        }
    }

    /// Logs in with the options' level and hash.
    pub async fn login(&mut self) -> Result<(), ClientError> {
        let request = Request::SetAccessMode {
            level: self.options.login_level,
            password_hash: self.options.password_hash,
        };
        match self.request(&request).await? {
            Reply::AccessMode { granted: true } => Ok(()),
            Reply::AccessMode { granted: false } => Err(ClientError::LoginRefused {
                level: self.options.login_level,
                hash: self.options.password_hash,
            }),
            other => Err(Self::unexpected(&request, &other)),
        }
    }

    /// `DeviceIdent`, `FirmwareVersion`, `SCdevicestate`.
    pub async fn identity(&mut self) -> Result<Identity, ClientError> {
        let mut id = Identity::default();
        if let Reply::DeviceIdent { name, version } =
            self.request(&Request::ReadDeviceIdent).await?
        {
            id.ident = Some(format!("{name} {version}"));
        }
        if let Reply::FirmwareVersion(v) = self.request(&Request::ReadFirmwareVersion).await? {
            id.firmware = Some(v.trim_end().to_owned());
        }
        if let Reply::DeviceState(s) = self.request(&Request::ReadDeviceState).await? {
            id.device_state = Some(s.code());
        }
        Ok(id)
    }

    /// Reads the configuration (LMS400: from one measurement frame).
    pub async fn read_config(&mut self) -> Result<DeviceConfig, ClientError> {
        let model = self.options.model;
        let mut config = DeviceConfig {
            model,
            scan: None,
            content: None,
            output: None,
            lms400_frame: None,
        };
        match model {
            Model::Lms111 => {
                let request = Request::ReadScanConfig;
                match self.request(&request).await? {
                    Reply::ScanConfig(s) => config.scan = Some(s),
                    other => return Err(Self::unexpected(&request, &other)),
                }
                if let Reply::ScanDataConfig(c) = self.request(&Request::ReadScanDataConfig).await?
                {
                    config.content = Some(c);
                }
                if let Reply::OutputRange(o) = self.request(&Request::ReadOutputRange).await? {
                    config.output = Some(o);
                }
            }
            Model::Lms400 => {
                let telegram = self.poll_scan().await?;
                if let Scan::Lms400(s) = &telegram.scan {
                    config.lms400_frame = Some(Lms400Geometry {
                        scan_frequency_hz: f64::from(s.scan_frequency),
                        start_angle_deg: deg(s.start_angle_1e4deg),
                        angular_step_deg: f64::from(s.angular_step_1e4deg) / ANGLE_UNITS_PER_DEG,
                        points: s.len(),
                    });
                }
            }
        }
        Ok(config)
    }

    /// Validates, applies and reads back frequency and step over the model's full field.
    /// Invalid settings are refused before any byte is sent; a device refusal is
    /// [`ClientError::Refused`] with its status code; a read back that differs is
    /// [`ClientError::NotApplied`].
    pub async fn configure(
        &mut self,
        frequency_hz: f64,
        step_deg: f64,
        save: bool,
    ) -> Result<Applied, ClientError> {
        let settings = check_settings(self.options.model, frequency_hz, step_deg)?;
        self.apply(&settings, save).await
    }

    /// Applies settings already validated by [`check_settings`].
    pub async fn apply(
        &mut self,
        settings: &ScanSettings,
        save: bool,
    ) -> Result<Applied, ClientError> {
        self.login().await?;
        let request = settings.to_request();
        let answer = match self.request(&request).await? {
            Reply::ScanConfigSet { status, config } => {
                if status != ScanConfigStatus::Ok {
                    return Err(refused("sMN mLMPsetscancfg", status.code()));
                }
                format!(
                    "sAN mLMPsetscancfg 0 (ok): {} Hz, {}°, {}° … {}°",
                    f64::from(config.scan_frequency_centihz) / SCAN_FREQUENCY_UNITS_PER_HZ,
                    f64::from(config.angular_step_1e4deg) / ANGLE_UNITS_PER_DEG,
                    deg(config.start_angle_1e4deg),
                    deg(config.stop_angle_1e4deg)
                )
            }
            Reply::Lms400ScanConfigSet {
                status,
                frequency,
                resolution,
                quality,
            } => {
                if status != 0 {
                    return Err(refused(
                        "sMN mSCsetscanconfig",
                        u8::try_from(status).unwrap_or(u8::MAX),
                    ));
                }
                format!(
                    "sAN mSCsetscanconfig 0 (ok): {} Hz, {}°, quality {quality}",
                    f64::from(frequency) / SCAN_FREQUENCY_UNITS_PER_HZ,
                    f64::from(resolution) / ANGLE_UNITS_PER_DEG
                )
            }
            other => return Err(Self::unexpected(&request, &other)),
        };
        if self.options.model == Model::Lms111 {
            self.expect_ack(&Request::WriteScanDataConfig(self.options.content))
                .await?;
            let output = OutputRange {
                sectors: 1,
                angular_step_1e4deg: settings.angular_step_1e4deg(),
                start_angle_1e4deg: settings.start_angle_1e4deg(),
                stop_angle_1e4deg: settings.stop_angle_1e4deg(),
            };
            self.expect_ack(&Request::WriteOutputRange(output)).await?;
        }
        if save {
            match self.request(&Request::WriteEeprom).await? {
                Reply::EepromWritten { ok: true } => {}
                other => return Err(Self::unexpected(&Request::WriteEeprom, &other)),
            }
        }
        self.run().await?;
        let read_back = self.read_config().await?;
        check_read_back(settings, &read_back)?;
        Ok(Applied { answer, read_back })
    }

    async fn expect_ack(&mut self, request: &Request) -> Result<(), ClientError> {
        match self.request(request).await? {
            Reply::ScanDataConfigWritten | Reply::OutputRangeWritten => Ok(()),
            other => Err(Self::unexpected(request, &other)),
        }
    }

    /// `sMN Run`: leave configuration mode (the LMS1xx resumes its output).
    pub async fn run(&mut self) -> Result<(), ClientError> {
        match self.request(&Request::Run).await? {
            Reply::Run { ok: true } => Ok(()),
            other => Err(Self::unexpected(&Request::Run, &other)),
        }
    }

    /// Starts the scan stream.
    pub async fn start_stream(&mut self) -> Result<(), ClientError> {
        match self.options.model {
            Model::Lms111 => {
                self.login().await?;
                let request = Request::StartMeasurement;
                match self.request(&request).await? {
                    Reply::MeasurementStarted { status: 0 } => {}
                    other => return Err(Self::unexpected(&request, &other)),
                }
                self.run().await?;
                let request = Request::SubscribeScanData { enabled: true };
                match self.request(&request).await? {
                    Reply::ScanDataSubscription { enabled: true } => Ok(()),
                    other => Err(Self::unexpected(&request, &other)),
                }
            }
            Model::Lms400 => {
                let request = Request::Lms400RequestData {
                    format: Lms400Format::DistanceRemission,
                };
                match self.request(&request).await? {
                    Reply::Lms400DataRequested { status: 0 } => Ok(()),
                    other => Err(Self::unexpected(&request, &other)),
                }
            }
        }
    }

    /// Stops the scan stream.
    pub async fn stop_stream(&mut self) -> Result<(), ClientError> {
        let request = match self.options.model {
            Model::Lms111 => Request::SubscribeScanData { enabled: false },
            Model::Lms400 => Request::Lms400StopData,
        };
        self.request(&request).await.map(|_| ())
    }

    /// The next streamed scan within `timeout` (`None`: none came).
    pub async fn next_scan(
        &mut self,
        timeout: Duration,
    ) -> Result<Option<ScanTelegram>, ClientError> {
        self.link.next_scan(timeout).await
    }

    /// One scan: LMS1xx `sRN LMDscandata`; LMS400 (no poll in its protocol) the first frame
    /// after `mLRreqdata`, then `mLRstopdata`.
    pub async fn poll_scan(&mut self) -> Result<ScanTelegram, ClientError> {
        let timeout = self.options.answer_timeout;
        match self.options.model {
            Model::Lms111 => {
                let (frame, reply) = self.link.exchange(&Request::PollScan, timeout).await?;
                match reply {
                    Reply::Scan { scan, .. } => Ok(ScanTelegram {
                        received: tokio::time::Instant::now(),
                        frame,
                        scan: Scan::Lmd(scan),
                    }),
                    other => Err(Self::unexpected(&Request::PollScan, &other)),
                }
            }
            Model::Lms400 => {
                self.start_stream().await?;
                let scan = self.next_scan(timeout).await?;
                self.stop_stream().await?;
                scan.ok_or(ClientError::Timeout {
                    command: "LMS400 measurement frame".to_owned(),
                    timeout_ms: u64::try_from(timeout.as_millis()).unwrap_or(u64::MAX),
                })
            }
        }
    }
}

fn refused(command: &str, code: u8) -> ClientError {
    ClientError::Refused {
        command: command.to_owned(),
        code,
        meaning: scan_status_meaning(code),
    }
}

/// `mLMPsetscancfg` status codes (reference §4).
pub fn scan_status_meaning(code: u8) -> &'static str {
    match ScanConfigStatus::from_code(code) {
        ScanConfigStatus::Ok => "ok",
        ScanConfigStatus::FrequencyError => "frequency error",
        ScanConfigStatus::ResolutionError => "resolution error",
        ScanConfigStatus::FrequencyAndResolutionError => "frequency and resolution error",
        ScanConfigStatus::ScanAreaError => "scan area error",
        ScanConfigStatus::OtherError => "other error",
        ScanConfigStatus::Unlisted(_) => "undocumented status",
    }
}

/// The device state code in words (reference §4).
pub fn device_state_meaning(code: u8) -> &'static str {
    match DeviceState::from_code(code) {
        DeviceState::Busy => "busy",
        DeviceState::Ready => "ready",
        DeviceState::Error => "error",
        DeviceState::Other(_) => "undocumented",
    }
}

fn check_read_back(settings: &ScanSettings, read_back: &DeviceConfig) -> Result<(), ClientError> {
    let Some((freq_hz, step_deg)) = read_back.frequency_and_step() else {
        return Err(ClientError::NotApplied {
            command: "read back".to_owned(),
            detail: "the device reported no scan configuration".to_owned(),
        });
    };
    let step_tolerance = match settings.model {
        Model::Lms111 => 1e-9,
        Model::Lms400 => LMS400_STEP_TOLERANCE_DEG,
    };
    if (freq_hz - settings.scan_frequency_hz).abs() > 1e-6
        || (step_deg - settings.angular_step_deg).abs() > step_tolerance
    {
        return Err(ClientError::NotApplied {
            command: "read back".to_owned(),
            detail: format!(
                "asked {} Hz/{}°, device reports {freq_hz} Hz/{step_deg}°",
                settings.scan_frequency_hz, settings.angular_step_deg
            ),
        });
    }
    Ok(())
}
