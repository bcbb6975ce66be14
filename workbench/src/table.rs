//! Result tables as polars DataFrames, with the unit in every column name, written as CSV or
//! Parquet on request; lengths rounded to the millimetre ([`to_mm`]).

use std::path::Path;

use polars::prelude::*;
use roadscan::output;

use crate::clearance::StructureClearance;
use crate::inventory::Inventory;

/// Metres rounded to the millimetre, the scanners' range resolution (LMS111 and LMS400 report
/// whole millimetres, LMS111 operating instructions §8, LMS400 telegram listing): more digits in
/// a table would be noise, not information.
pub fn to_mm(m: f64) -> f64 {
    (m * 1000.0).round() / 1000.0
}

/// A ratio (remission, continuity, fade index) to three decimals: the LMS remission is an
/// 8-bit value (LMS111 telegram listing, RSSI channel), 1/255 ≈ 0.004.
pub fn thousandths(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// One row per structure and lane.
pub fn clearance_frame(structures: &[StructureClearance]) -> PolarsResult<DataFrame> {
    let rows: Vec<_> = structures
        .iter()
        .flat_map(|s| s.lanes.iter().map(move |l| (s, l)))
        .collect();
    df!(
        "structure" => rows.iter().map(|(s, _)| s.name.clone()).collect::<Vec<_>>(),
        "kind" => rows.iter().map(|(s, _)| s.kind.name()).collect::<Vec<_>>(),
        "lane" => rows.iter().map(|(_, l)| l.lane).collect::<Vec<_>>(),
        "min_clearance_m" => rows.iter().map(|(_, l)| to_mm(l.min_clearance_m)).collect::<Vec<_>>(),
        "chainage_m" => rows.iter().map(|(_, l)| to_mm(l.chainage_m)).collect::<Vec<_>>(),
        "offset_from_left_border_m" => rows.iter().map(|(_, l)| to_mm(l.offset_from_left_border_m)).collect::<Vec<_>>(),
        "scanner" => rows.iter().map(|(_, l)| l.scanner.name()).collect::<Vec<_>>(),
        "uncertainty_m" => rows.iter().map(|(_, l)| to_mm(l.uncertainty_m)).collect::<Vec<_>>(),
        "vehicle_lane" => rows.iter().map(|(_, l)| l.vehicle_lane).collect::<Vec<_>>(),
        "pass" => rows.iter().map(|(_, l)| l.pass).collect::<Vec<_>>(),
        "complete" => rows.iter().map(|(_, l)| l.complete).collect::<Vec<_>>(),
        "equal_minima_chainages_m" => rows.iter().map(|(_, l)| l.equal_minima_m.iter().map(|[a, b]| format!("{a:.3}-{b:.3}")).collect::<Vec<_>>().join(" ")).collect::<Vec<_>>(),
    )
}

/// The inventory's tables: (name, frame).
pub fn inventory_frames(inv: &Inventory) -> PolarsResult<Vec<(&'static str, DataFrame)>> {
    let secs = &inv.sections;
    let lanes = df!(
        "from_m" => secs.iter().map(|l| to_mm(l.from_m)).collect::<Vec<_>>(),
        "to_m" => secs.iter().map(|l| to_mm(l.to_m)).collect::<Vec<_>>(),
        "lane_count" => secs.iter().map(|l| l.lane_count as u32).collect::<Vec<_>>(),
        "predicted_lanes" => secs.iter().map(|l| l.predicted_lanes as u32).collect::<Vec<_>>(),
        "lane_widths_m" => secs.iter().map(|l| l.widths_m.iter().map(|w| format!("{w:.3}")).collect::<Vec<_>>().join(" ")).collect::<Vec<_>>(),
        "vehicle_lane" => secs.iter().map(|l| l.vehicle_lane as u32).collect::<Vec<_>>(),
        "right_border_m" => secs.iter().map(|l| l.right_border_m.map(to_mm)).collect::<Vec<_>>(),
        "left_border" => secs.iter().map(|l| l.left_border).collect::<Vec<_>>(),
    )?;
    let lines = df!(
        "from_m" => inv.lines.iter().map(|l| to_mm(l.from_m)).collect::<Vec<_>>(),
        "to_m" => inv.lines.iter().map(|l| to_mm(l.to_m)).collect::<Vec<_>>(),
        "centre_m" => inv.lines.iter().map(|l| to_mm(l.centre_m)).collect::<Vec<_>>(),
        "width_m" => inv.lines.iter().map(|l| to_mm(l.width_m)).collect::<Vec<_>>(),
        "style" => inv.lines.iter().map(|l| l.style.name()).collect::<Vec<_>>(),
        "continuity_ratio" => inv.lines.iter().map(|l| thousandths(l.continuity)).collect::<Vec<_>>(),
        "remission_ratio" => inv.lines.iter().map(|l| thousandths(l.remission)).collect::<Vec<_>>(),
        "fade_index" => inv.lines.iter().map(|l| l.fade.map(thousandths)).collect::<Vec<_>>(),
        "predicted" => inv.lines.iter().map(|l| l.predicted).collect::<Vec<_>>(),
    )?;
    let rows: Vec<_> = secs
        .iter()
        .flat_map(|s| s.curbs.iter().map(move |c| (s, c)))
        .collect();
    let curbs = df!(
        "from_m" => rows.iter().map(|(s, _)| to_mm(s.from_m)).collect::<Vec<_>>(),
        "to_m" => rows.iter().map(|(s, _)| to_mm(s.to_m)).collect::<Vec<_>>(),
        "side" => rows.iter().map(|(_, c)| c.side).collect::<Vec<_>>(),
        "kind" => rows.iter().map(|(_, c)| c.kind).collect::<Vec<_>>(),
        "face_m" => rows.iter().map(|(_, c)| to_mm(c.face_m)).collect::<Vec<_>>(),
        "height_m" => rows.iter().map(|(_, c)| to_mm(c.height_m)).collect::<Vec<_>>(),
    )?;
    let markings = df!(
        "kind" => inv.markings.iter().map(|m| m.kind).collect::<Vec<_>>(),
        "from_m" => inv.markings.iter().map(|m| to_mm(m.from_m)).collect::<Vec<_>>(),
        "to_m" => inv.markings.iter().map(|m| to_mm(m.to_m)).collect::<Vec<_>>(),
        "offset_from_m" => inv.markings.iter().map(|m| to_mm(m.offset_from_m)).collect::<Vec<_>>(),
        "offset_to_m" => inv.markings.iter().map(|m| to_mm(m.offset_to_m)).collect::<Vec<_>>(),
        "remission_ratio" => inv.markings.iter().map(|m| thousandths(m.remission)).collect::<Vec<_>>(),
        "fade_index" => inv.markings.iter().map(|m| m.fade.map(thousandths)).collect::<Vec<_>>(),
        "below_threshold" => inv.markings.iter().map(|m| m.below_threshold).collect::<Vec<_>>(),
    )?;
    Ok(vec![
        ("lanes", lanes),
        ("lines", lines),
        ("curbs", curbs),
        ("markings", markings),
    ])
}

/// Writes `df` as CSV (header row) to `path`; an existing file only with `force`
/// ([`roadscan::output::create`]).
pub fn write_csv(df: &mut DataFrame, path: &Path, force: bool) -> anyhow::Result<()> {
    let mut f = output::create(path, force)?;
    CsvWriter::new(&mut f)
        .include_header(true)
        .finish(df)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))
}

/// Writes `df` as Parquet to `path`; an existing file only with `force`.
pub fn write_parquet(df: &mut DataFrame, path: &Path, force: bool) -> anyhow::Result<()> {
    let f = output::create(path, force)?;
    ParquetWriter::new(f)
        .finish(df)
        .map(|_| ())
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))
}

/// `path` with `-name` inserted before its extension (one file per inventory table).
pub fn with_suffix(path: &Path, name: &str) -> std::path::PathBuf {
    let stem = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let ext = path
        .extension()
        .map_or_else(String::new, |e| format!(".{}", e.to_string_lossy()));
    path.with_file_name(format!("{stem}-{name}{ext}"))
}
