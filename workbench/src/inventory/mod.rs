//! Road inventory along the run: lanes, lines, curbs and surface markings [thesis §4.2–4.4].
//!
//! Per cross-section results of the road monitor are gathered along the chainage: stripes at
//! a steady lateral position become line tracks (type from their continuity), the rest of the
//! paint becomes markings (clusters in chainage × offset), boundaries become curbs and walls,
//! and lanes come from [`lanes::layout`] per stretch.

pub mod lanes;
mod tracks;

use serde::Serialize;

use crate::survey::Survey;
use roadscan::monitor::curbs::BoundaryKind;
use roadscan::monitor::fade::{fade_index, FadeConfig};
pub use tracks::{LineStyle, LineTrack, Marking};

/// Stretch over which lanes and curbs are summarised, m.
pub const STRETCH_M: f64 = 50.0;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LaneStretch {
    pub from_m: f64,
    pub to_m: f64,
    pub lane_count: usize,
    pub widths_m: Vec<f64>,
    /// 1-based, from the left.
    pub vehicle_lane: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurbStretch {
    pub from_m: f64,
    pub to_m: f64,
    pub side: &'static str,
    pub kind: &'static str,
    pub offset_m: f64,
    pub height_m: f64,
}

/// The whole inventory of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Inventory {
    pub lanes: Vec<LaneStretch>,
    pub lines: Vec<LineTrack>,
    pub curbs: Vec<CurbStretch>,
    pub markings: Vec<Marking>,
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// The inventory of `survey`.
pub fn inventory(survey: &Survey, fade: &FadeConfig) -> Inventory {
    let cal = &survey.calibration;
    let end = survey
        .sections
        .iter()
        .filter_map(|s| s.chainage_m)
        .fold(0.0, f64::max);
    let mut lanes_out = Vec::new();
    let mut curbs = Vec::new();
    let mut from = 0.0;
    let all: Vec<_> = survey.sections.iter().collect();
    let whole = lanes::layout(&all, cal.lane_width_m, cal.left_shoulder_m);
    while from < end {
        let to = (from + STRETCH_M).min(end);
        let near: Vec<_> = survey
            .sections
            .iter()
            .filter(|s| s.chainage_m.is_some_and(|c| c >= from && c < to))
            .collect();
        let lay = lanes::layout(&near, cal.lane_width_m, cal.left_shoulder_m);
        lanes_out.push(LaneStretch {
            from_m: from,
            to_m: to,
            lane_count: lay.lanes.len(),
            widths_m: lay.lanes.iter().map(|l| l.0 - l.1).collect(),
            vehicle_lane: lay.vehicle_lane + 1,
        });
        for (side, pick) in [("left", true), ("right", false)] {
            let bs: Vec<_> = near
                .iter()
                .filter_map(|s| if pick { s.left } else { s.right })
                .collect();
            if bs.len() * 2 < near.len().max(1) {
                continue;
            }
            let walls = bs.iter().filter(|b| b.kind == BoundaryKind::Wall).count();
            curbs.push(CurbStretch {
                from_m: from,
                to_m: to,
                side,
                kind: if walls * 2 > bs.len() { "wall" } else { "curb" },
                offset_m: median(bs.iter().map(|b| lay.offset_m(b.y_m)).collect())
                    .unwrap_or(f64::NAN),
                height_m: median(bs.iter().map(|b| b.height_m).collect()).unwrap_or(f64::NAN),
            });
        }
        from = to;
    }
    let (lines, markings) = tracks::track(survey, &whole, fade);
    let _ = fade_index;
    Inventory {
        lanes: lanes_out,
        lines,
        curbs,
        markings,
    }
}
