//! `roadscan status`, `roadscan stop`, `roadscan event`: clients of the recorder's control
//! socket (protocol: docs/control-protocol.md).

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use roadscan::control::{default_socket, ControlClient, Request};
use serde_json::Value;

#[derive(Debug, clap::Args)]
pub struct StatusArgs {
    /// Print the status object as JSON.
    #[arg(long)]
    pub json: bool,
    /// Keep printing at this rate (Hz) until interrupted.
    #[arg(long, value_name = "HZ")]
    pub watch: Option<f64>,
    /// Control socket (default: $XDG_RUNTIME_DIR/roadscan/control.sock or
    /// /tmp/roadscan-$UID/control.sock).
    #[arg(long, value_name = "PATH")]
    pub socket: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct StopArgs {
    #[arg(long, value_name = "PATH")]
    pub socket: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct EventArgs {
    /// Short label, e.g. bridge_start, km_12.
    pub label: String,
    /// Free text.
    #[arg(long)]
    pub text: Option<String>,
    #[arg(long, value_name = "PATH")]
    pub socket: Option<PathBuf>,
}

fn socket(s: &Option<PathBuf>) -> PathBuf {
    s.clone().unwrap_or_else(default_socket)
}

pub fn status(args: StatusArgs) -> anyhow::Result<ExitCode> {
    let mut client = ControlClient::connect(&socket(&args.socket))?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut print = |v: &Value| -> anyhow::Result<()> {
        if args.json {
            serde_json::to_writer(&mut out, v)?;
            writeln!(out)?;
        } else {
            out.write_all(render(v).as_bytes())?;
        }
        out.flush()?;
        Ok(())
    };
    match args.watch {
        Some(rate_hz) => {
            client.send(&Request::Subscribe {
                rate_hz,
                live: false,
            })?;
            loop {
                print(&client.next_answer()?)?;
            }
        }
        None => print(&client.request(&Request::Status)?)?,
    }
    Ok(ExitCode::SUCCESS)
}

pub fn stop(args: StopArgs) -> anyhow::Result<ExitCode> {
    let mut client = ControlClient::connect(&socket(&args.socket))?;
    client.request(&Request::Stop).context("stop")?;
    writeln!(std::io::stdout(), "recorder stopping")?;
    Ok(ExitCode::SUCCESS)
}

pub fn event(args: EventArgs) -> anyhow::Result<ExitCode> {
    let mut client = ControlClient::connect(&socket(&args.socket))?;
    client.request(&Request::Event {
        kind: None,
        label: Some(args.label),
        text: args.text,
    })?;
    Ok(ExitCode::SUCCESS)
}

fn render(v: &Value) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let get = |k: &str| v.get(k).cloned().unwrap_or(Value::Null);
    let _ = writeln!(
        s,
        "recording {}  run {}  {:.1} s  {:.1} MB",
        get("recording"),
        get("run").as_str().unwrap_or("-"),
        get("duration_s").as_f64().unwrap_or(0.0),
        get("file_bytes").as_f64().unwrap_or(0.0) / 1e6
    );
    for sensor in v
        .get("sensors")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        let f = |k: &str| sensor.get(k).cloned().unwrap_or(Value::Null);
        let _ = writeln!(
            s,
            "  {:<10} {:<10} {:>8} Hz  lost {:<6} {}",
            f("name").as_str().unwrap_or("?"),
            f("state").as_str().unwrap_or("?"),
            f("rate_hz")
                .as_f64()
                .map_or("-".to_owned(), |r| format!("{r:.1}")),
            f("lost"),
            f("error").as_str().unwrap_or("")
        );
    }
    s
}
