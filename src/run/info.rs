//! What a run holds: duration, per-channel counts and rates, lost telegrams, gaps, events,
//! time alignment — computed from the file's raw bytes, not from counters the recorder kept.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;
use serde_json::Value;

use super::reader::{read_run_quiet, ReaderError, RunItem};
use super::scanner::Skipped;
use super::schema::{
    Protocol, CH_CONFIGURED_RATE_HZ, CH_KIND, EVENTS_TOPIC, META_COUNTERS, META_TIMESYNC,
    TIMESYNC_TOPIC,
};
use super::stamp;
use crate::sensors::lms::client::LossCounter;

/// An interval longer than this many nominal periods counts as a gap.
pub const GAP_PERIODS: f64 = 5.0;
/// Shortest gap counted on a channel without a configured rate, s.
pub const UNCONFIGURED_GAP_MIN_S: f64 = 1.5;
/// Events listed in full (the count covers all).
pub const MAX_EVENTS_LISTED: usize = 200;
/// Skipped regions listed in the text summary (the JSON lists all).
pub const MAX_SKIPPED_LISTED: usize = 20;

#[derive(Debug, Clone, Serialize)]
pub struct ChannelSummary {
    /// Topic (`/lms111`).
    pub name: String,
    pub kind: Option<String>,
    pub encoding: String,
    pub messages: u64,
    pub bytes: u64,
    /// Messages per second over the channel's own first-to-last span.
    pub rate_hz: Option<f64>,
    pub configured_rate_hz: Option<f64>,
    /// Telegrams missing by the sensor's counter; `None` where the protocol has none.
    pub lost: Option<u64>,
    /// Counter sequences that restarted (sensor reconnect or restart).
    pub sequence_restarts: Option<u64>,
    /// Intervals longer than [`GAP_PERIODS`] nominal periods.
    pub gaps: u64,
    pub longest_interval_s: Option<f64>,
    pub first_log_time_ns: Option<u64>,
    pub last_log_time_ns: Option<u64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct RunInfo {
    pub path: String,
    /// Closed properly (footer present).
    pub complete: bool,
    pub cut: Option<String>,
    /// Regions of the file that could not be read (offset, bytes, reason), in file order.
    pub skipped: Vec<Skipped>,
    /// Messages dropped because their channel was declared nowhere readable.
    pub undeclared_messages: u64,
    /// Messages the summary section counts, when it is readable.
    pub summary_messages: Option<u64>,
    pub start_utc_ns: Option<u64>,
    pub duration_s: Option<f64>,
    pub messages: u64,
    pub channels: Vec<ChannelSummary>,
    pub event_counts: BTreeMap<String, u64>,
    pub events: Vec<Value>,
    /// Last `/timesync` estimate per clock (or the closing metadata).
    pub alignment: BTreeMap<String, Value>,
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
}

#[derive(Default)]
struct Acc {
    summary: Option<ChannelSummary>,
    protocol: Option<Protocol>,
    loss: Option<LossCounter>,
    last_t: Option<u64>,
    intervals: Vec<u64>,
}

/// Reads `path` through and summarises it.
pub fn summarise(path: &Path) -> Result<RunInfo, ReaderError> {
    let mut acc: BTreeMap<u16, Acc> = BTreeMap::new();
    let mut events = Vec::new();
    let mut event_counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut alignment = BTreeMap::new();
    let mut metadata = BTreeMap::new();
    let mut first = None::<u64>;
    let mut last = None::<u64>;
    let outcome = read_run_quiet(path, |item| match item {
        RunItem::Channel(c) => {
            let protocol = Protocol::from_encoding(&c.encoding);
            let counted = matches!(
                protocol,
                Some(Protocol::ColaB | Protocol::ColaA | Protocol::Mtdata2)
            );
            let a = acc.entry(c.id).or_default();
            a.protocol = protocol;
            a.loss = counted.then(LossCounter::new);
            a.summary = Some(ChannelSummary {
                name: c.topic.clone(),
                kind: c.metadata.get(CH_KIND).cloned(),
                encoding: c.encoding.clone(),
                messages: 0,
                bytes: 0,
                rate_hz: None,
                configured_rate_hz: c
                    .metadata
                    .get(CH_CONFIGURED_RATE_HZ)
                    .and_then(|v| v.parse().ok()),
                lost: None,
                sequence_restarts: None,
                gaps: 0,
                longest_interval_s: None,
                first_log_time_ns: None,
                last_log_time_ns: None,
            });
        }
        RunItem::Message {
            channel,
            log_time_ns,
            data,
            ..
        } => {
            first = Some(first.map_or(log_time_ns, |f| f.min(log_time_ns)));
            last = Some(last.map_or(log_time_ns, |l| l.max(log_time_ns)));
            if channel.topic == EVENTS_TOPIC {
                if let Ok(mut v) = serde_json::from_slice::<Value>(data) {
                    let kind = v.get("kind").and_then(Value::as_str).unwrap_or("?");
                    *event_counts.entry(kind.to_owned()).or_default() += 1;
                    if events.len() < MAX_EVENTS_LISTED {
                        if let Some(o) = v.as_object_mut() {
                            o.insert("log_time_ns".into(), log_time_ns.into());
                        }
                        events.push(v);
                    }
                }
            } else if channel.topic == TIMESYNC_TOPIC {
                if let Ok(v) = serde_json::from_slice::<Value>(data) {
                    let clock = v.get("clock").and_then(Value::as_str).unwrap_or("?");
                    alignment.insert(clock.to_owned(), v);
                }
            }
            let Some(a) = acc.get_mut(&channel.id) else {
                return;
            };
            if let Some(loss) = a.loss.as_mut() {
                let counter = match a.protocol {
                    Some(Protocol::Mtdata2) => stamp::mtdata2(data).counter,
                    _ => stamp::lms(data).counter,
                };
                if let Some(c) = counter {
                    loss.observe(c);
                }
            }
            if let Some(prev) = a.last_t {
                a.intervals.push(log_time_ns.saturating_sub(prev));
            }
            a.last_t = Some(log_time_ns);
            if let Some(s) = a.summary.as_mut() {
                s.messages += 1;
                s.bytes += data.len() as u64;
                s.first_log_time_ns.get_or_insert(log_time_ns);
                s.last_log_time_ns = Some(log_time_ns);
            }
        }
        RunItem::Metadata { name, metadata: m } => {
            if name == META_TIMESYNC {
                for (clock, json) in m {
                    if let Ok(v) = serde_json::from_str::<Value>(json) {
                        alignment.insert(clock.clone(), v);
                    }
                }
            }
            if name != META_COUNTERS || !m.is_empty() {
                metadata.insert(name.to_owned(), m.clone());
            }
        }
    })?;
    let mut channels: Vec<ChannelSummary> = acc.into_values().filter_map(finish_channel).collect();
    for c in &mut channels {
        if c.lost.is_none() && c.encoding == Protocol::Jpeg.encoding() {
            c.lost = counted_lost(&metadata, &c.name);
        }
    }
    Ok(RunInfo {
        path: path.display().to_string(),
        complete: outcome.complete,
        cut: outcome.cut,
        skipped: outcome.skipped,
        undeclared_messages: outcome.undeclared,
        summary_messages: outcome.summary_messages,
        start_utc_ns: first,
        duration_s: first
            .zip(last)
            .map(|(f, l)| l.saturating_sub(f) as f64 * 1e-9),
        messages: outcome.messages,
        channels,
        event_counts,
        events,
        alignment,
        metadata,
    })
}

/// Frames a camera lost by the recorder's count (`roadscan.counters`, written when the run
/// closed): a JPEG stream has no counter of its own to re-count from the file.
fn counted_lost(metadata: &BTreeMap<String, BTreeMap<String, String>>, topic: &str) -> Option<u64> {
    let json = metadata
        .get(META_COUNTERS)?
        .get(topic.strip_prefix('/').unwrap_or(topic))?;
    serde_json::from_str::<Value>(json)
        .ok()?
        .get("lost")?
        .as_u64()
}

fn finish_channel(a: Acc) -> Option<ChannelSummary> {
    let mut s = a.summary?;
    if let (Some(f), Some(l)) = (s.first_log_time_ns, s.last_log_time_ns) {
        if l > f && s.messages > 1 {
            s.rate_hz = Some((s.messages - 1) as f64 / ((l - f) as f64 * 1e-9));
        }
    }
    if let Some(loss) = a.loss {
        s.lost = Some(loss.lost);
        s.sequence_restarts = Some(loss.restarts);
    }
    // The configured rate when known; else the mean rate, which for bursty sensors (a GPS
    // sending its sentences per epoch back to back) is no period, hence the floor.
    let limit_s = match s.configured_rate_hz.filter(|hz| *hz > 0.0) {
        Some(hz) => Some(GAP_PERIODS / hz),
        None => s
            .rate_hz
            .filter(|hz| *hz > 0.0)
            .map(|hz| (GAP_PERIODS / hz).max(UNCONFIGURED_GAP_MIN_S)),
    };
    if let Some(limit_s) = limit_s {
        let limit_ns = (limit_s * 1e9) as u64;
        s.gaps = a.intervals.iter().filter(|&&d| d > limit_ns).count() as u64;
    }
    s.longest_interval_s = a.intervals.iter().max().map(|&d| d as f64 * 1e-9);
    Some(s)
}

/// Human-readable summary for the terminal.
pub fn render_text(info: &RunInfo) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(out, "run       {}", info.path);
    let state = match (&info.cut, info.skipped.last()) {
        _ if info.complete => "complete".to_owned(),
        (Some(_), Some(last)) => format!(
            "cut short at offset {} — `roadscan recover` makes it whole",
            last.offset
        ),
        (Some(cut), None) => format!("cut short ({cut}) — `roadscan recover` makes it whole"),
        (None, _) => "cut short (no footer) — `roadscan recover` makes it whole".to_owned(),
    };
    let _ = writeln!(out, "state     {state}");
    if !info.skipped.is_empty() || info.undeclared_messages > 0 {
        let bytes: u64 = info.skipped.iter().map(|s| s.bytes).sum();
        let _ = writeln!(
            out,
            "damaged   {} bytes not read in {} region{} — `roadscan recover` keeps the rest",
            bytes,
            info.skipped.len(),
            if info.skipped.len() == 1 { "" } else { "s" }
        );
        for s in info.skipped.iter().take(MAX_SKIPPED_LISTED) {
            let _ = writeln!(out, "          {s}");
        }
        if info.skipped.len() > MAX_SKIPPED_LISTED {
            let _ = writeln!(
                out,
                "          … {} more (--json lists all)",
                info.skipped.len() - MAX_SKIPPED_LISTED
            );
        }
        if info.undeclared_messages > 0 {
            let _ = writeln!(
                out,
                "          {} messages dropped: their channel's record was in a damaged region",
                info.undeclared_messages
            );
        }
    }
    match info.duration_s {
        Some(d) => {
            let of = match info.summary_messages {
                Some(n) if n != info.messages => format!(" (the summary counts {n})"),
                _ => String::new(),
            };
            let _ = writeln!(out, "duration  {d:.3} s, {} messages{of}", info.messages);
        }
        None => {
            let _ = writeln!(out, "duration  (no messages)");
        }
    }
    let _ = writeln!(
        out,
        "{:<22} {:>9} {:>10} {:>8} {:>6} {:>6}",
        "channel", "messages", "rate Hz", "lost", "gaps", "MB"
    );
    for c in &info.channels {
        let opt = |v: Option<String>| v.unwrap_or_else(|| "-".into());
        let _ = writeln!(
            out,
            "{:<22} {:>9} {:>10} {:>8} {:>6} {:>6.2}",
            c.name,
            c.messages,
            opt(c.rate_hz.map(|r| format!("{r:.2}"))),
            opt(c.lost.map(|l| l.to_string())),
            c.gaps,
            c.bytes as f64 / 1e6
        );
    }
    if !info.event_counts.is_empty() {
        let counts: Vec<String> = info
            .event_counts
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        let _ = writeln!(out, "events    {}", counts.join(", "));
    }
    for (clock, v) in &info.alignment {
        let _ = writeln!(out, "alignment {clock}: {v}");
    }
    out
}
