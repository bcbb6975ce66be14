//! `roadscan lms ADDR VERB`: talk to a SICK LMS111 / LMS400 (or the emulator) from the shell.

use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context as _;
use roadscan::sensors::lms::client::{
    check_settings, device_state_meaning, ClientOptions, DeviceConfig, LmsClient, ScanStream,
    StreamStats,
};
use roadscan::sensors::lms::device::{Model, ScanSettings};
use roadscan::sensors::lms::framing::{encode_frame, Dialect};
use serde_json::json;
use tokio::time::Instant;

use super::decode::json;
use roadscan::sensors::lms::client::Scan;

/// One polled scan in the shape `roadscan decode` prints (`sRA`: a poll answer).
fn scan_json(scan: &Scan) -> serde_json::Value {
    serde_json::Value::Object(match scan {
        Scan::Lmd(s) => json::scan("sRA", s, true),
        Scan::Lms400(s) => json::lms400_scan(s, true),
    })
}

/// `println!` that reports a closed stdout (e.g. `| head`) as an error instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*).context("cannot write to stdout")?
    }};
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scanner address, HOST:PORT (e.g. 192.168.0.1:2111, or the emulator's 127.0.0.1:2111).
    addr: String,
    /// Scanner model: decides login, commands and valid settings.
    #[arg(long, value_enum, default_value_t = ModelArg::Lms111)]
    model: ModelArg,
    /// Dialect: CoLa-B (binary) or CoLa-A (ASCII).
    #[arg(long, value_enum, default_value_t = ColaArg::B)]
    cola: ColaArg,
    /// Time allowed for each answer, ms.
    #[arg(long, default_value_t = 2000, value_name = "MS")]
    timeout_ms: u64,
    #[command(subcommand)]
    verb: Verb,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ModelArg {
    Lms111,
    Lms400,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ColaArg {
    A,
    B,
}

#[derive(Debug, clap::Subcommand)]
enum Verb {
    /// Device identity, firmware version and state.
    Ident,
    /// Show the scan configuration, or change it (--frequency and --resolution together).
    Config {
        /// Scan frequency, Hz (LMS111: 25 or 50; LMS400: 200…500).
        #[arg(long, requires = "resolution")]
        frequency: Option<f64>,
        /// Angular resolution, degrees (LMS111: 0.25 or 0.5; LMS400: 0.1…1).
        #[arg(long, requires = "frequency")]
        resolution: Option<f64>,
        /// Also save the configuration to the device's EEPROM (mEEwriteall).
        #[arg(long)]
        save: bool,
    },
    /// One scan as JSON on stdout.
    Scan {
        /// Also save the scan's frame, byte for byte, to this file (`roadscan decode` reads it).
        #[arg(long, value_name = "PATH")]
        raw: Option<std::path::PathBuf>,
        /// Overwrite --raw if it exists already.
        #[arg(long)]
        force: bool,
    },
    /// Stream scans and report rate, received and lost telegrams.
    Stream {
        /// How long to stream, s.
        #[arg(long, default_value_t = 10)]
        seconds: u64,
        /// One JSON object per second and a final summary object.
        #[arg(long)]
        json: bool,
        /// Configure this scan frequency first (Hz; re-applied after a reconnect).
        #[arg(long, requires = "resolution")]
        frequency: Option<f64>,
        /// Configure this angular resolution first (degrees).
        #[arg(long, requires = "frequency")]
        resolution: Option<f64>,
    },
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    runtime.block_on(run_async(args))
}

fn options(args: &Args) -> ClientOptions {
    let model = match args.model {
        ModelArg::Lms111 => Model::Lms111,
        ModelArg::Lms400 => Model::Lms400,
    };
    let dialect = match args.cola {
        ColaArg::A => Dialect::ColaA,
        ColaArg::B => Dialect::ColaB,
    };
    let mut options = ClientOptions::new(model, dialect);
    options.answer_timeout = Duration::from_millis(args.timeout_ms);
    options
}

async fn run_async(args: Args) -> anyhow::Result<ExitCode> {
    let options = options(&args);
    match args.verb {
        Verb::Ident => {
            let mut client = LmsClient::connect(&args.addr, options).await?;
            let id = client.identity().await?;
            say!(
                "device:   {}",
                id.ident.as_deref().unwrap_or("(not reported)")
            );
            say!(
                "firmware: {}",
                id.firmware.as_deref().unwrap_or("(not reported)")
            );
            match id.device_state {
                Some(s) => say!("state:    {s} ({})", device_state_meaning(s)),
                None => say!("state:    (not reported)"),
            }
        }
        Verb::Config {
            frequency: None, ..
        } => {
            let mut client = LmsClient::connect(&args.addr, options).await?;
            print_config(&client.read_config().await?)?;
        }
        Verb::Config {
            frequency: Some(frequency_hz),
            resolution: Some(resolution_deg),
            save,
        } => {
            // Validated before connecting: refused settings never reach the device.
            let settings = check_settings(options.model, frequency_hz, resolution_deg)?;
            let mut client = LmsClient::connect(&args.addr, options).await?;
            let applied = client.apply(&settings, save).await?;
            say!("device answer: {}", applied.answer);
            say!("read back:");
            print_config(&applied.read_back)?;
        }
        Verb::Config { .. } => anyhow::bail!("give --frequency and --resolution together"),
        Verb::Scan { raw, force } => {
            roadscan::output::ensure_free(raw.as_deref(), force)?;
            let mut client = LmsClient::connect(&args.addr, options).await?;
            let scan = client.poll_scan().await?;
            if let Some(path) = raw {
                let bytes = encode_frame(scan.frame.dialect, &scan.frame.payload);
                roadscan::output::write(&path, &bytes, force)?;
            }
            say!("{}", scan_json(&scan.scan));
        }
        Verb::Stream {
            seconds,
            json,
            frequency,
            resolution,
        } => {
            let settings = match (frequency, resolution) {
                (Some(f), Some(r)) => Some(check_settings(options.model, f, r)?),
                _ => None,
            };
            stream(&args.addr, options, settings, seconds, json).await?
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn print_config(config: &DeviceConfig) -> anyhow::Result<()> {
    say!("{}", config.to_string().trim_end());
    Ok(())
}

async fn stream(
    addr: &str,
    options: ClientOptions,
    settings: Option<ScanSettings>,
    seconds: u64,
    json_out: bool,
) -> anyhow::Result<()> {
    let mut stream = ScanStream::open_with(addr, options, settings).await?;
    let start = Instant::now();
    let end = start + Duration::from_secs(seconds);
    let mut second = 1u64;
    let mut window = stream.stats();
    let mut first_at: Option<Instant> = None;
    let mut last_at = start;
    loop {
        let now = Instant::now();
        if now >= end {
            break;
        }
        let next_report = start + Duration::from_secs(second);
        match tokio::time::timeout_at(next_report.min(end), stream.next()).await {
            Ok(Ok(scan)) => {
                first_at.get_or_insert(scan.received);
                last_at = scan.received;
            }
            Ok(Err(err)) => return Err(err.into()),
            Err(_) => {}
        }
        if Instant::now() >= next_report {
            let stats = stream.stats();
            let received = stats.received - window.received;
            let lost = stats.lost - window.lost;
            if json_out {
                say!(
                    "{}",
                    json!({"second": second, "received": received, "lost": lost,
                           "rate_hz": received as f64, "reconnects": stats.reconnects})
                );
            } else {
                say!("{second:>4} s  {received:>5} scans/s  lost {lost}");
            }
            window = stats;
            second += 1;
        }
    }
    let stats = stream.stats();
    stream.close().await;
    let rate_hz = mean_rate_hz(&stats, first_at, last_at);
    if json_out {
        say!(
            "{}",
            json!({"summary": true, "rate_hz": rate_hz, "lost": stats.lost,
                   "received": stats.received, "reconnects": stats.reconnects,
                   "seconds": seconds})
        );
    } else {
        say!(
            "rate {rate_hz:.2} Hz, received {}, lost {}, reconnects {}",
            stats.received,
            stats.lost,
            stats.reconnects
        );
    }
    Ok(())
}

/// Mean arrival rate between the first and last scan: (n − 1) intervals over their span.
fn mean_rate_hz(stats: &StreamStats, first: Option<Instant>, last: Instant) -> f64 {
    match first {
        Some(first) if stats.received > 1 && last > first => {
            (stats.received - 1) as f64 / (last - first).as_secs_f64()
        }
        _ => 0.0,
    }
}
