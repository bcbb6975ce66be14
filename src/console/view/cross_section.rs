//! Live cross-section of both scanners in the vehicle frame (behind the vehicle looking
//! forward: its left on the left), the scanners drawn at their calibration offsets; a ratatui
//! `Canvas`. Low-bandwidth mode draws a one-line summary instead (a canvas repaints each frame).

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::canvas::{Canvas, Line as CanvasLine, Points};
use ratatui::widgets::{Paragraph, Widget};

use super::panel;
use crate::console::model::Model;

pub struct CrossSection<'a>(pub &'a Model);

/// One scanner on the canvas: colour, points and optical centre (screen x, z), m.
type Drawn = (Color, Vec<(f64, f64)>, (f64, f64));

/// Half the width shown, m (a two-lane road with kerbs).
pub const HALF_WIDTH_M: f64 = 8.0;
/// Height shown, m (tunnel ceilings up to ~6 m).
pub const TOP_M: f64 = 6.5;

/// Labels along the road (screen x, text): metres left (L) and right (R) of the centre line.
const SCALE_ACROSS: [(f64, &str); 5] = [
    (-6.0, "6L"),
    (-3.0, "3L"),
    (0.0, "0"),
    (3.0, "3R"),
    (6.0, "6R"),
];
/// Labels up the left edge (height above the road, text).
const SCALE_UP: [(f64, &str); 3] = [(2.0, "2"), (4.0, "4"), (6.0, "6m")];

/// Screen x of a vehicle-frame lateral position (y left → screen left).
pub fn screen_x(y_m: f64) -> f64 {
    -y_m
}

impl Widget for CrossSection<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let m = self.0;
        let t = &m.theme;
        let live = m.status.as_ref().and_then(|s| s.live.as_ref());
        if m.low_bandwidth {
            let text = live.map_or("no live scans".into(), |l| {
                l.scans
                    .iter()
                    .map(|s| format!("{} {} pts", s.model, s.points.len()))
                    .collect::<Vec<_>>()
                    .join("  ")
            });
            Paragraph::new(Line::styled(text, t.value))
                .block(panel(m, "Cross-section"))
                .render(area, buf);
            return;
        }
        let scans: Vec<Drawn> = live
            .map(|l| {
                l.scans
                    .iter()
                    .map(|s| {
                        let colour = if s.model == "LMS400" {
                            t.lms400
                        } else {
                            t.lms111
                        };
                        let pts = s
                            .points
                            .iter()
                            .map(|p| (screen_x(f64::from(p[0]) / 1e3), f64::from(p[1]) / 1e3))
                            .collect();
                        let o = (
                            screen_x(f64::from(s.origin_mm[0]) / 1e3),
                            f64::from(s.origin_mm[1]) / 1e3,
                        );
                        (colour, pts, o)
                    })
                    .collect()
            })
            .unwrap_or_default();
        let markings: Vec<(f64, f64)> = live
            .map(|l| {
                l.markings
                    .iter()
                    .map(|k| (screen_x(k.lateral_m), 0.0))
                    .collect()
            })
            .unwrap_or_default();
        let road = t.road;
        let marking = t.marking;
        let label = t.dim;
        Canvas::default()
            .block(panel(m, "Cross-section m  ◆ scanner  ▲ marking"))
            .marker(Marker::Braille)
            .x_bounds([-HALF_WIDTH_M, HALF_WIDTH_M])
            .y_bounds([-0.5, TOP_M])
            .paint(move |ctx| {
                ctx.draw(&CanvasLine::new(
                    -HALF_WIDTH_M,
                    0.0,
                    HALF_WIDTH_M,
                    0.0,
                    road,
                ));
                for (colour, pts, _) in &scans {
                    ctx.draw(&Points::new(pts, *colour));
                }
                ctx.layer();
                for (colour, _, o) in &scans {
                    ctx.print(o.0, o.1, Line::styled("◆", *colour));
                }
                for &(x, _) in &markings {
                    ctx.print(x, 0.0, Line::styled("▲", marking));
                }
                // The scale: metres left and right of the centre line, height above the road.
                for (x, text) in SCALE_ACROSS {
                    ctx.print(x, -0.5, Line::styled(text, label));
                }
                for (z, text) in SCALE_UP {
                    ctx.print(-HALF_WIDTH_M, z, Line::styled(text, label));
                }
            })
            .render(area, buf);
    }
}
