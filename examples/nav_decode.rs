//! Run the navigation decoder over a file, as `roadscan decode FILE --format …` will:
//! `cargo run --example nav_decode -- nmea ../shared/data/nav/gpsd-nmea/mt3339.log`.

use std::process::ExitCode;

use roadscan::sensors::nav_decode::{decode_nav_to_json_lines, NavFormat};

fn main() -> anyhow::Result<ExitCode> {
    let mut args = std::env::args().skip(1);
    let (Some(format), Some(path)) = (args.next(), args.next()) else {
        eprintln!("usage: nav_decode nmea|ubx|mtdata2 FILE");
        return Ok(ExitCode::from(2));
    };
    let format = match format.as_str() {
        "nmea" => NavFormat::Nmea,
        "ubx" => NavFormat::Ubx,
        "mtdata2" => NavFormat::Mtdata2,
        other => anyhow::bail!("unknown format {other:?}: expected nmea, ubx or mtdata2"),
    };
    let input = std::fs::read(&path).map_err(|e| anyhow::anyhow!("reading {path}: {e}"))?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    decode_nav_to_json_lines(format, &input, &mut out)?;
    Ok(ExitCode::SUCCESS)
}
