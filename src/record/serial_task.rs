//! One serial sensor on its own thread: opens the device through `serialport` (a real UART
//! or a pseudo-terminal alike), cuts the stream into frames and unframed bytes, records
//! both, stamps and aligns the frames, and reopens the device when it goes away.
//! Optional PPS on DCD is watched by a second thread (TIOCMIWAIT, as gpsd does).

use std::io::Read;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tracing::{info, warn};

use super::run_state::Shared;
use super::sim_state;
use super::split::{Piece, Splitter};
use super::status::{Epoch, LinkState};
use crate::run::schema::{Event, EventKind, Protocol};
use crate::run::stamp::{self, Stamp};
use crate::sensors::gps::nmea::UtcDate;
use crate::sensors::lms::client::LossCounter;
use crate::sensors::odo::chainage::Step;
use crate::sensors::odo::reading::{self as odo_reading, OdometerSource};
use crate::survey::{FlowControl, Parity, PpsLine, SerialSensor};

/// Read timeout: how often the thread looks at the stop flag.
const READ_TIMEOUT: Duration = Duration::from_millis(100);
/// Wait between attempts to open a missing device.
const REOPEN_DELAY: Duration = Duration::from_millis(500);
/// Bytes read per call.
const READ_BYTES: usize = 4096;
/// Garbage events are written at most this often per sensor (the bytes are all kept).
const GARBAGE_EVENT_INTERVAL: Duration = Duration::from_secs(1);
/// Odometer reset / impossible-step events likewise (each break is counted in the next one).
const BREAK_EVENT_INTERVAL: Duration = Duration::from_secs(1);

pub struct SerialContext {
    pub shared: Arc<Shared>,
    pub index: usize,
    pub cfg: SerialSensor,
    /// Where `device = "sim"` looks.
    pub sim_state: PathBuf,
    pub ticks_per_m: Option<f64>,
    pub stop: Arc<AtomicBool>,
}

fn device_path(ctx: &SerialContext) -> Result<PathBuf, String> {
    if ctx.cfg.from_sim() {
        sim_state::device_for(&ctx.sim_state, ctx.cfg.sensor_kind()).map_err(|e| e.to_string())
    } else {
        Ok(PathBuf::from(&ctx.cfg.device))
    }
}

fn open(cfg: &SerialSensor, path: &str) -> serialport::Result<serialport::TTYPort> {
    let data_bits = match cfg.data_bits {
        5 => serialport::DataBits::Five,
        6 => serialport::DataBits::Six,
        7 => serialport::DataBits::Seven,
        _ => serialport::DataBits::Eight,
    };
    serialport::new(path, cfg.baud)
        .data_bits(data_bits)
        .parity(match cfg.parity {
            Parity::None => serialport::Parity::None,
            Parity::Odd => serialport::Parity::Odd,
            Parity::Even => serialport::Parity::Even,
        })
        .stop_bits(if cfg.stop_bits == 2 {
            serialport::StopBits::Two
        } else {
            serialport::StopBits::One
        })
        .flow_control(match cfg.flow_control {
            FlowControl::None => serialport::FlowControl::None,
            FlowControl::Software => serialport::FlowControl::Software,
            FlowControl::Hardware => serialport::FlowControl::Hardware,
        })
        .timeout(READ_TIMEOUT)
        .open_native()
}

/// The thread body; returns when `stop` is set.
pub fn run(ctx: SerialContext) {
    let name = ctx.cfg.name.clone();
    let mut reader = StreamState::new(&ctx);
    let pps: Arc<Mutex<Option<Instant>>> = Arc::new(Mutex::new(None));
    while !ctx.stop.load(Ordering::Relaxed) {
        let path = match device_path(&ctx) {
            Ok(p) => p,
            Err(e) => {
                reader.state(LinkState::Connecting, Some(e));
                std::thread::sleep(REOPEN_DELAY);
                continue;
            }
        };
        let shown = path.display().to_string();
        let mut port = match open(&ctx.cfg, &shown) {
            Ok(p) => p,
            Err(e) => {
                reader.state(LinkState::Connecting, Some(format!("{shown}: {e}")));
                std::thread::sleep(REOPEN_DELAY);
                continue;
            }
        };
        // Bytes queued before the device was opened have no honest receive time.
        if let Err(e) = serialport::SerialPort::clear(&port, serialport::ClearBuffer::Input) {
            warn!(sensor = %name, %e, "cannot discard stale input");
        }
        info!(sensor = %name, device = %shown, "serial device open");
        ctx.shared
            .with_sensor(ctx.index, |s| s.source = shown.clone());
        ctx.shared
            .event(Event::new(EventKind::SensorConnected, &shown).sensor(&name));
        reader.state(LinkState::Streaming, None);
        let pps_thread = (ctx.cfg.pps == PpsLine::Dcd)
            .then(|| spawn_pps(&ctx, &port, pps.clone()))
            .flatten();
        let mut buf = vec![0u8; READ_BYTES];
        while !ctx.stop.load(Ordering::Relaxed) {
            match port.read(&mut buf) {
                Ok(0) => std::thread::sleep(READ_TIMEOUT),
                Ok(n) => reader.bytes(buf.get(..n).unwrap_or_default(), Instant::now(), &pps),
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    warn!(sensor = %name, device = %shown, %e, "serial device lost");
                    ctx.shared.event(
                        Event::new(EventKind::SensorDisconnected, e.to_string()).sensor(&name),
                    );
                    reader.state(LinkState::Connecting, Some(e.to_string()));
                    break;
                }
            }
        }
        drop(port);
        // The PPS thread may wait in TIOCMIWAIT for an edge that never comes (its own
        // descriptor keeps the line open): it is left to end with the process, not joined.
        drop(pps_thread);
    }
}

/// PPS edges on DCD: the host instant of the latest rising edge.
fn spawn_pps(
    ctx: &SerialContext,
    port: &serialport::TTYPort,
    last: Arc<Mutex<Option<Instant>>>,
) -> Option<std::thread::JoinHandle<()>> {
    use std::os::unix::io::AsRawFd;
    let clone = match port.try_clone_native() {
        Ok(c) => c,
        Err(e) => {
            warn!(sensor = %ctx.cfg.name, %e, "PPS: cannot watch DCD");
            return None;
        }
    };
    let stop = ctx.stop.clone();
    let shared = ctx.shared.clone();
    let name = ctx.cfg.name.clone();
    std::thread::Builder::new()
        .name(format!("pps-{name}"))
        .spawn(move || {
            let fd = clone.as_raw_fd();
            while !stop.load(Ordering::Relaxed) {
                // SAFETY: `fd` stays open for this thread's life (`clone` owns it);
                // TIOCMIWAIT takes the modem-line mask by value.
                let rc = unsafe { libc::ioctl(fd, libc::TIOCMIWAIT, libc::TIOCM_CD) };
                let at = Instant::now();
                if rc != 0 {
                    let e = std::io::Error::last_os_error();
                    shared.event(
                        Event::new(EventKind::Alarm, format!("PPS on DCD unavailable: {e}"))
                            .sensor(&name),
                    );
                    return;
                }
                let mut lines: libc::c_int = 0;
                // SAFETY: TIOCMGET writes one c_int through the pointer.
                let rc = unsafe { libc::ioctl(fd, libc::TIOCMGET, &mut lines) };
                if rc == 0 && lines & libc::TIOCM_CD != 0 {
                    if let Ok(mut l) = last.lock() {
                        *l = Some(at);
                    }
                }
            }
        })
        .ok()
}

/// Framing and stamping state of one serial stream (kept across reopenings).
struct StreamState {
    shared: Arc<Shared>,
    index: usize,
    name: String,
    protocol: Protocol,
    splitter: Splitter,
    date: Option<UtcDate>,
    ticks_per_m: Option<f64>,
    garbage_since_event: u64,
    last_garbage_event: Option<Instant>,
    breaks_since_event: u64,
    last_break_event: Option<Instant>,
    clock: crate::timesync::Unwrapper,
    loss: LossCounter,
}

impl StreamState {
    fn new(ctx: &SerialContext) -> Self {
        let protocol = ctx.cfg.protocol();
        Self {
            shared: ctx.shared.clone(),
            index: ctx.index,
            name: ctx.cfg.name.clone(),
            protocol,
            splitter: Splitter::new(protocol),
            date: None,
            ticks_per_m: ctx.ticks_per_m,
            garbage_since_event: 0,
            last_garbage_event: None,
            breaks_since_event: 0,
            last_break_event: None,
            clock: Default::default(),
            loss: LossCounter::new(),
        }
    }

    fn state(&self, state: LinkState, error: Option<String>) {
        self.shared.with_sensor(self.index, |s| {
            s.state = state;
            s.error = error;
        });
    }

    fn bytes(&mut self, bytes: &[u8], at: Instant, pps: &Mutex<Option<Instant>>) {
        for piece in self.splitter.push(bytes) {
            match piece {
                Piece::Frame(frame) => self.frame(&frame, at, pps),
                Piece::Unframed(junk) => self.unframed(&junk, at),
            }
        }
    }

    fn frame(&mut self, frame: &[u8], at: Instant, pps: &Mutex<Option<Instant>>) {
        let ubx = frame.starts_with(&[0xB5, 0x62]);
        let s: Stamp = match self.protocol {
            Protocol::Mtdata2 => stamp::mtdata2(frame),
            _ if ubx => stamp::ubx(frame),
            _ => stamp::nmea_line(frame, &mut self.date),
        };
        let publish = s.utc_ns.or(s.sensor_clock_ns);
        self.shared.record(self.index, false, at, publish, frame);
        if let Some(utc) = s.utc_ns {
            self.shared.clock_sample(&self.name, i128::from(utc), at);
            // The PPS edge before this sentence marks the top of the second it names.
            let edge = pps.lock().ok().and_then(|mut p| p.take());
            if let Some(edge) = edge.filter(|e| at.duration_since(*e) < Duration::from_secs(1)) {
                let second_ns = utc - utc % 1_000_000_000;
                self.shared.clock_sample(
                    &format!("{}_pps", self.name),
                    i128::from(second_ns),
                    edge,
                );
            }
        } else if let Some(ns) = s.sensor_clock_ns.filter(|_| !ubx) {
            let ns = match self.protocol {
                // SampleTimeFine is a u32 of 10 kHz ticks: unwrap in ticks.
                Protocol::Mtdata2 => self.clock.unwrap(ns / 100_000, 1 << 32) * 100_000,
                _ => ns,
            };
            self.shared.clock_sample(&self.name, i128::from(ns), at);
        }
        let protocol = self.protocol;
        let tpm = self.ticks_per_m;
        let at_ns = self.shared.clock.utc_ns(at);
        let odometer_source = match protocol {
            Protocol::Ubx => OdometerSource::UbxSingleTick,
            _ => OdometerSource::CounterLine,
        };
        let step = self.shared.with_nav(|n| match protocol {
            Protocol::Mtdata2 => {
                n.mtdata2(frame);
                None
            }
            _ => match odo_reading::decode(frame) {
                // The configured protocol names the odometer's source (a u-blox receiver
                // sends its ticks among other messages, the emulator both forms).
                Some(r) if r.source == odometer_source => n
                    .odometer
                    .reading(at_ns, r, tpm)
                    .map(|step| (step, r.source)),
                Some(_) => None,
                None if !ubx => {
                    n.nmea(frame);
                    None
                }
                None => None,
            },
        });
        if let Some((step, source)) = step.flatten() {
            self.odometer_break(step, source, at);
        }
        let lost = s.counter.map(|c| self.count(c)).unwrap_or(0);
        // Sentences of one GPS fix share its time (untimed GSA/GSV join it): the rate counts
        // fixes, as `rate_hz` in the survey is given.
        let epoch = match (protocol, ubx, s.utc_ns) {
            (Protocol::Nmea, false, Some(t)) | (Protocol::Ubx, true, Some(t)) => Epoch::Stamped(t),
            (Protocol::Nmea, false, None) => Epoch::Current,
            (Protocol::Ubx, true, None) | (Protocol::CounterLine, false, _) => Epoch::Own,
            (Protocol::Mtdata2, ..) => Epoch::Own,
            // Another protocol on the same line (the emulator's ESF-MEAS beside the counter
            // line): kept in the run, not counted in the configured protocol's rate.
            _ => Epoch::Current,
        };
        self.shared.with_sensor(self.index, |st| {
            st.message_in_epoch(at, frame.len(), epoch);
            st.lost += lost;
        });
    }

    /// A counter reset or an impossible step of the odometer: an event at the chainage where
    /// it happened (the distance carries on from there).
    /// At most one event a second ([`BREAK_EVENT_INTERVAL`]): a counter that keeps going back
    /// (an encoder that counts down at standstill) is one event with `count`, not hundreds.
    fn odometer_break(&mut self, step: Step, source: OdometerSource, at: Instant) {
        let (Some(label), Some(text)) = (step.label(), step.describe(source)) else {
            return;
        };
        self.breaks_since_event += 1;
        let due = self
            .last_break_event
            .is_none_or(|t| at.duration_since(t) >= BREAK_EVENT_INTERVAL);
        if !due {
            return;
        }
        warn!(sensor = %self.name, count = self.breaks_since_event, "{text}");
        self.shared.event(
            Event::new(EventKind::Gap, text)
                .label(label)
                .sensor(&self.name)
                .count(self.breaks_since_event),
        );
        self.breaks_since_event = 0;
        self.last_break_event = Some(at);
    }

    /// MTData2 PacketCounter: telegrams lost since the previous one.
    fn count(&mut self, counter: u16) -> u64 {
        let lost = self.loss.observe(counter);
        if lost > 0 {
            self.shared.event(
                Event::new(EventKind::Gap, "packet counter jumped")
                    .sensor(&self.name)
                    .count(lost),
            );
        }
        lost
    }

    fn unframed(&mut self, junk: &[u8], at: Instant) {
        self.shared.record(self.index, true, at, None, junk);
        self.shared
            .with_sensor(self.index, |s| s.unframed_bytes += junk.len() as u64);
        self.garbage_since_event += junk.len() as u64;
        let due = self
            .last_garbage_event
            .is_none_or(|t| at.duration_since(t) >= GARBAGE_EVENT_INTERVAL);
        if due {
            self.shared.event(
                Event::new(EventKind::Garbage, "bytes outside any frame, kept raw")
                    .sensor(&self.name)
                    .count(self.garbage_since_event),
            );
            self.garbage_since_event = 0;
            self.last_garbage_event = Some(at);
        }
    }
}
