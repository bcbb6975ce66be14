//! Log set-up shared by both programs: `tracing` to stderr, so stdout stays clean for JSON.

/// Installs the subscriber: `-v` info, `-vv` debug, `-vvv` trace, warnings otherwise;
/// `RUST_LOG` overrides.
pub fn init(verbose: u8) {
    let default = match verbose {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
}
