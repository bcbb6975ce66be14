//! A scan stream that survives dead links: no scan within a few scan periods (or an I/O
//! error) closes the connection, and the stream reconnects with exponential back-off,
//! logs in, re-applies the settings and restarts streaming. Lost telegrams are counted
//! from the telegram counter; a reconnect starts a new counter sequence.

use std::time::Duration;

use tokio::time::Instant;
use tracing::{info, warn};

use super::{Backoff, ClientError, ClientOptions, LmsClient, LossCounter, Scan, ScanTelegram};
use crate::sensors::lms::device::{Model, ScanSettings};

/// Counters of a [`ScanStream`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StreamStats {
    pub received: u64,
    /// Telegrams missing according to the telegram counter.
    pub lost: u64,
    /// Successful reconnections after a dead link.
    pub reconnects: u64,
    /// Counter sequences that restarted without a reconnect (device restart, duplicates).
    pub counter_restarts: u64,
}

/// A self-healing stream of scans from one scanner.
#[derive(Debug)]
pub struct ScanStream {
    addr: String,
    options: ClientOptions,
    settings: Option<ScanSettings>,
    client: Option<LmsClient>,
    loss: LossCounter,
    backoff: Backoff,
    reconnects: u64,
    /// Scan period last seen (from the telegrams' scan frequency).
    period: Duration,
    /// No scan has arrived on the current connection yet.
    awaiting_first: bool,
}

impl ScanStream {
    /// Connects and starts streaming with the device's current settings.
    pub async fn open(addr: &str, options: ClientOptions) -> Result<Self, ClientError> {
        Self::open_with(addr, options, None).await
    }

    /// Connects, applies `settings`, starts streaming; reconnections re-apply them.
    pub async fn open_with(
        addr: &str,
        options: ClientOptions,
        settings: Option<ScanSettings>,
    ) -> Result<Self, ClientError> {
        let period = settings
            .unwrap_or(options.model.default_settings())
            .scan_frequency_hz;
        let mut stream = Self {
            addr: addr.to_owned(),
            backoff: Backoff::new(options.backoff_initial, options.backoff_max),
            options,
            settings,
            client: None,
            loss: LossCounter::new(),
            reconnects: 0,
            period: Duration::from_secs_f64(1.0 / period.max(1.0)),
            awaiting_first: true,
        };
        stream.client = Some(stream.start().await?);
        Ok(stream)
    }

    async fn start(&self) -> Result<LmsClient, ClientError> {
        let mut client = LmsClient::connect(&self.addr, self.options.clone()).await?;
        if let Some(settings) = &self.settings {
            client.apply(settings, false).await?;
        }
        client.start_stream().await?;
        Ok(client)
    }

    pub fn stats(&self) -> StreamStats {
        StreamStats {
            received: self.loss.received,
            lost: self.loss.lost,
            reconnects: self.reconnects,
            counter_restarts: self.loss.restarts,
        }
    }

    /// How long without a scan means the link is dead.
    pub fn dead_after(&self) -> Duration {
        if self.awaiting_first {
            // The first scan after (re)starting may take a configuration change to settle.
            return self.options.answer_timeout;
        }
        (self.period * self.options.dead_link_periods).max(self.options.dead_link_min)
    }

    /// The next scan; reconnects as often as needed (bound it with a timeout).
    pub async fn next(&mut self) -> Result<ScanTelegram, ClientError> {
        loop {
            let dead_after = self.dead_after();
            let Some(client) = self.client.as_mut() else {
                self.reconnect().await;
                continue;
            };
            match client.next_scan(dead_after).await {
                Ok(Some(telegram)) => {
                    self.observe(&telegram);
                    return Ok(telegram);
                }
                Ok(None) => {
                    warn!(addr = %self.addr, timeout_ms = dead_after.as_millis() as u64, "no scan: link dead, reconnecting");
                    self.drop_link();
                }
                Err(err) => {
                    warn!(addr = %self.addr, %err, "stream broken, reconnecting");
                    self.drop_link();
                }
            }
        }
    }

    fn observe(&mut self, telegram: &ScanTelegram) {
        self.awaiting_first = false;
        self.backoff.reset();
        let lost = self.loss.observe(telegram.scan.telegram_counter());
        if lost > 0 {
            warn!(addr = %self.addr, lost, "telegrams lost");
        }
        let hz = match &telegram.scan {
            Scan::Lmd(s) => s.scan_frequency_hz(),
            Scan::Lms400(s) => f64::from(s.scan_frequency),
        };
        if hz > 0.0 {
            self.period = Duration::from_secs_f64(1.0 / hz);
        }
    }

    fn drop_link(&mut self) {
        self.client = None;
        self.loss.resync();
        self.awaiting_first = true;
    }

    /// Tries until a connection streams again, waiting longer after each failure.
    async fn reconnect(&mut self) {
        loop {
            let delay = self.backoff.next_delay();
            tokio::time::sleep(delay).await;
            match self.start().await {
                Ok(client) => {
                    self.reconnects += 1;
                    info!(addr = %self.addr, reconnects = self.reconnects, "reconnected");
                    self.client = Some(client);
                    return;
                }
                Err(err) => {
                    warn!(addr = %self.addr, %err, retry_in_ms = delay.as_millis() as u64, "reconnect failed")
                }
            }
        }
    }

    /// Stops streaming (best effort) and closes the connection.
    pub async fn close(mut self) {
        if let Some(mut client) = self.client.take() {
            let deadline = Instant::now() + self.options.answer_timeout;
            if let Ok(Err(err)) = tokio::time::timeout_at(deadline, client.stop_stream()).await {
                warn!(addr = %self.addr, %err, "stop stream failed");
            }
        }
    }

    pub fn model(&self) -> Model {
        self.options.model
    }
}
