//! Result tables as printed on a terminal (`clearance`, `road`): one row per item, the unit in
//! every header, heights and widths in millimetres, chainages and offsets in metres.
//!
//! The CSV/Parquet tables ([`crate::table`]) keep SI metres for scripts; these are for a
//! reader. Lengths are shown to the scanners' resolution: 1 mm for heights and widths (the
//! LMS111/LMS400 report ranges in whole millimetres), 0.1 m along and across the road.

use comfy_table::presets::UTF8_FULL_CONDENSED;
use comfy_table::{CellAlignment, ContentArrangement, Table};

use crate::clearance::StructureClearance;
use crate::inventory::Inventory;

/// Widest table printed, characters (a terminal wider than this is not filled).
const MAX_WIDTH: u16 = 160;

fn table(header: &[&str]) -> Table {
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED)
        .set_content_arrangement(ContentArrangement::Dynamic)
        .set_width(MAX_WIDTH)
        .set_header(header.iter().copied());
    t
}

/// Right-aligns every column but those named (text columns).
fn align_numbers(t: &mut Table, text_columns: &[usize]) {
    for i in 0..t.column_count() {
        if let Some(c) = t.column_mut(i) {
            if !text_columns.contains(&i) {
                c.set_cell_alignment(CellAlignment::Right);
            }
        }
    }
}

/// Metres as whole millimetres.
fn mm(m: f64) -> String {
    format!("{:.0}", m * 1000.0)
}

/// Metres to a decimetre (chainage, offsets).
fn dm(m: f64) -> String {
    format!("{m:.1}")
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".to_owned(), |x| format!("{x:.digits$}"))
}

/// One row per structure and lane; `pass` only when a required clearance was given.
pub fn clearance(structures: &[StructureClearance], required_m: Option<f64>) -> String {
    let mut header = vec![
        "structure",
        "kind",
        "lane",
        "min clearance mm",
        "± mm",
        "at chainage m",
        "from left border m",
        "scanner",
        "vehicle's lane",
        "seen whole",
    ];
    if required_m.is_some() {
        header.push("pass");
    }
    let mut t = table(&header);
    for s in structures.iter().filter(|s| !s.lanes.is_empty()) {
        for l in &s.lanes {
            let mut row = vec![
                s.name.clone(),
                s.kind.name().to_owned(),
                l.lane.to_string(),
                mm(l.min_clearance_m),
                mm(l.uncertainty_m),
                dm(l.chainage_m),
                dm(l.offset_from_left_border_m),
                l.scanner.name().to_owned(),
                yes(l.vehicle_lane).to_owned(),
                yes(l.complete).to_owned(),
            ];
            if required_m.is_some() {
                row.push(match l.pass {
                    Some(true) => "pass".to_owned(),
                    Some(false) => "FAIL".to_owned(),
                    None => "–".to_owned(),
                });
            }
            t.add_row(row);
        }
    }
    align_numbers(&mut t, &[0, 1, 7, 8, 9, 10]);
    t.to_string()
}

/// The inventory's tables as (name, text), in the order of [`crate::table::inventory_frames`].
pub fn inventory(inv: &Inventory) -> Vec<(&'static str, String)> {
    let mut lanes = table(&[
        "from m",
        "to m",
        "lanes",
        "predicted lanes",
        "lane widths mm",
        "vehicle's lane",
        "right border m",
        "left border",
    ]);
    for s in &inv.sections {
        let widths: Vec<String> = s.widths_m.iter().map(|&w| mm(w)).collect();
        lanes.add_row(vec![
            dm(s.from_m),
            dm(s.to_m),
            s.lane_count.to_string(),
            s.predicted_lanes.to_string(),
            widths.join(" "),
            s.vehicle_lane.to_string(),
            opt(s.right_border_m, 1),
            s.left_border.to_owned(),
        ]);
    }
    align_numbers(&mut lanes, &[4, 7]);
    let mut lines = table(&[
        "from m",
        "to m",
        "centre from left border m",
        "width mm",
        "style",
        "continuity %",
        "remission",
        "fade index",
        "predicted",
    ]);
    for l in &inv.lines {
        lines.add_row(vec![
            dm(l.from_m),
            dm(l.to_m),
            format!("{:.2}", l.centre_m),
            mm(l.width_m),
            l.style.name().to_owned(),
            format!("{:.0}", 100.0 * l.continuity),
            format!("{:.2}", l.remission),
            opt(l.fade, 2),
            yes(l.predicted).to_owned(),
        ]);
    }
    align_numbers(&mut lines, &[4, 8]);
    let mut curbs = table(&[
        "from m",
        "to m",
        "side",
        "kind",
        "face from left border m",
        "height mm",
    ]);
    for s in &inv.sections {
        for c in &s.curbs {
            curbs.add_row(vec![
                dm(s.from_m),
                dm(s.to_m),
                c.side.to_owned(),
                c.kind.to_owned(),
                format!("{:.2}", c.face_m),
                mm(c.height_m),
            ]);
        }
    }
    align_numbers(&mut curbs, &[2, 3]);
    let mut markings = table(&[
        "kind",
        "from m",
        "to m",
        "from left border m",
        "to left border m",
        "remission",
        "fade index",
        "repaint",
    ]);
    for m in &inv.markings {
        markings.add_row(vec![
            m.kind.to_owned(),
            dm(m.from_m),
            dm(m.to_m),
            format!("{:.2}", m.offset_from_m),
            format!("{:.2}", m.offset_to_m),
            format!("{:.2}", m.remission),
            opt(m.fade, 2),
            yes(m.below_threshold).to_owned(),
        ]);
    }
    align_numbers(&mut markings, &[0, 7]);
    vec![
        ("lanes", lanes.to_string()),
        ("lines", lines.to_string()),
        ("curbs", curbs.to_string()),
        ("markings", markings.to_string()),
    ]
}
