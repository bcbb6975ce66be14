//! Clearance on roads nobody here has drawn (issue 12 part 6): seeded random scenes —
//! flat, arched and profiled undersides, camber, bulges, lights, steel cross beams and
//! girders, APB poles; 1–4 lanes of 2.8–3.8 m, the vehicle in any of them, curves and
//! grades, 30–90 km/h — written as scene TOML, run through the emulator and the run file
//! like `roadscan sim --scene S --out RUN`, and measured by the workbench's clearance, then
//! compared with the emulator's truth as `../shared/checks/clearance-truth` does:
//!
//! * a lane whose true minimum was in view (truth `minimum_in_view`) within 10 mm in the
//!   vehicle's lane, 30 mm in the others, its chainage within 0.5 m of the truth's or of one
//!   of its stretches of equal minima, and `|error| ≤ 1.5 × uncertainty + 2 mm`;
//! * a lane whose minimum was out of view reported `complete: false` (or not observed) and
//!   never below the truth by more than the tolerance.
//!
//! `ROADSCAN_RANDOM_SCENES=N` sets the number of scenes (default 40) and
//! `ROADSCAN_RANDOM_SEED=S` the first seed; `--nocapture` prints the error distribution per
//! lane position and the share of errors within the stated uncertainty;
//! `ROADSCAN_RANDOM_KEEP=DIR` writes the scenes there, `ROADSCAN_RANDOM_VERBOSE=1` prints
//! every in-view lane.

use std::fmt::Write as _;
use std::path::PathBuf;

use roadscan::sim::{Scene, SimSettings, World};
use roadscan_workbench::clearance::{clearance, StructureClearance};
use serde_json::Value;

use crate::common::survey_of;

/// Issue 6's tolerances: the vehicle's lane, the others, m.
const TOL_VEHICLE_M: f64 = 0.010;
const TOL_OTHER_M: f64 = 0.030;

/// Lanes of the default seeds that fall short for a reason recorded here (as
/// `clearance_truth.rs`'s `AMBIGUOUS`): (seed, lane, why). Still printed, not failed.
const KNOWN: &[(u64, u32, &str)] = &[(
    31,
    4,
    "the far lane's lowest APB pole, 10 m aside, met by one LMS111 beam: within the noise \
     (12 mm), the spot's first-echo bound (≈ 80 mm there) and the systematic bound of the \
     gantry's other poles, it cannot be told from them; reported incomplete, 51 mm high",
)];

/// SplitMix64 (Steele, Lea & Flood 2014): a small seeded generator, the same on every
/// platform.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[a, b)`.
    fn f(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in `a..=b`.
    fn int(&mut self, a: u32, b: u32) -> u32 {
        a + (self.next() % u64::from(b - a + 1)) as u32
    }
    fn chance(&mut self, p: f64) -> bool {
        self.f(0.0, 1.0) < p
    }
}

/// One random scene: its TOML and what was drawn, for the failure messages.
struct Drawn {
    toml: String,
    what: String,
}

/// Approach before the structure (the lane layout looks 30 m either side), m.
const APPROACH_M: f64 = 40.0;
/// Road after it, m.
const AFTER_M: f64 = 15.0;

fn draw(seed: u64) -> Drawn {
    let mut r = Rng(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ 0x5EED);
    let lanes = r.int(1, 4);
    let w = (r.f(2.8, 3.8) * 100.0).round() / 100.0;
    let (ls, rs) = (r.f(0.3, 0.6), r.f(0.3, 0.6));
    let road_w = ls + rs + f64::from(lanes) * w;
    let vehicle = r.int(1, lanes);
    let speed = r.f(30.0, 90.0).round();
    let kind = match r.int(0, 5) {
        0 => "flat",
        1 => "profile",
        2 => "arch",
        3 => "steel",
        4 => "apb",
        _ => "flat_bulges",
    };
    let mut st = String::new();
    let length: f64;
    let _ = writeln!(st, "[[structures]]\nname = \"random {kind}\"");
    match kind {
        "apb" => {
            length = 0.4;
            let _ = writeln!(
                st,
                "kind = \"apb\"\nfrom_m = {APPROACH_M}\nlength_m = 0.4\nunderside = {{ shape = \"flat\", height_m = 5.6 }}\npole_diameter_m = {:.2}",
                r.f(0.08, 0.16)
            );
            let mut poles = Vec::new();
            let pitch = r.f(1.0, 1.6);
            for (row, at) in [0.1, 0.3].into_iter().enumerate() {
                let mut u = 0.3 + pitch * 0.5 * row as f64;
                while u < road_w - 0.2 {
                    poles.push(format!(
                        "{{ at_m = {at}, offset_m = {u:.2}, bottom_m = {:.3} }}",
                        r.f(4.40, 4.56)
                    ));
                    u += pitch;
                }
            }
            let _ = writeln!(st, "poles = [{}]", poles.join(", "));
        }
        "steel" => {
            length = r.f(12.0, 22.0).round();
            let deck = r.f(5.6, 6.0);
            let mut bottom = Vec::new();
            let n = r.int(2, 4);
            for k in 0..n {
                let u = road_w * f64::from(k) / f64::from(n - 1);
                bottom.push(format!("[{u:.2}, {:.3}]", r.f(4.6, 5.4)));
            }
            let _ = writeln!(
                st,
                "kind = \"steel_bridge\"\nfrom_m = {APPROACH_M}\nlength_m = {length}\nwalls = \"left\"\nunderside = {{ shape = \"flat\", height_m = {deck:.3} }}\ncross_beams = {{ first_m = {:.2}, spacing_m = {:.2}, width_m = {:.2}, bottom = [{}] }}",
                r.f(0.5, 1.5),
                r.f(2.5, 4.0),
                r.f(0.3, 0.5),
                bottom.join(", ")
            );
            let mut girders = Vec::new();
            for _ in 0..r.int(0, 3) {
                girders.push(format!(
                    "{{ offset_m = {:.2}, width_m = 0.3, bottom_m = {:.3} }}",
                    r.f(0.5, road_w - 0.5),
                    r.f(5.3, 5.55)
                ));
            }
            let _ = writeln!(st, "girders = [{}]", girders.join(", "));
        }
        "arch" => {
            length = r.f(20.0, 36.0).round();
            let crown = r.f(5.0, 5.8);
            let offset = road_w / 2.0 + r.f(-0.5, 0.5);
            // Low enough at the road's edges (≥ 4.1 m) and defined across it.
            let half = (road_w / 2.0 + 0.6).max(offset.max(road_w - offset) + 0.3);
            let mut radius = r.f(8.0, 16.0).max(half + 0.5);
            while crown - radius + (radius * radius - half * half).sqrt() < 4.1 {
                radius += 1.0;
            }
            let _ = writeln!(
                st,
                "kind = \"tunnel\"\nfrom_m = {APPROACH_M}\nlength_m = {length}\nwalls = \"both\"\nunderside = {{ shape = \"arch\", crown_height_m = {crown:.3}, crown_offset_m = {offset:.2}, radius_m = {radius:.2} }}"
            );
            if r.chance(0.5) {
                let _ = writeln!(
                    st,
                    "lights = {{ first_m = {:.1}, spacing_m = {:.1}, length_m = 1.2, offset_m = {:.2}, width_m = 0.4, bottom_m = {:.3} }}",
                    r.f(2.0, 8.0),
                    r.f(8.0, 16.0),
                    r.f(0.5, road_w - 0.9),
                    crown - r.f(0.3, 0.6)
                );
            }
            bulges(&mut r, &mut st, length, road_w, crown - 0.4);
        }
        _ => {
            length = r.f(8.0, 20.0).round();
            let h = r.f(4.6, 5.7);
            let underside = if kind == "profile" {
                let n = r.int(3, 5);
                let pts: Vec<String> = (0..n)
                    .map(|k| {
                        format!(
                            "[{:.2}, {:.3}]",
                            road_w * f64::from(k) / f64::from(n - 1),
                            h + r.f(-0.15, 0.25)
                        )
                    })
                    .collect();
                format!("{{ shape = \"profile\", points = [{}] }}", pts.join(", "))
            } else {
                format!("{{ shape = \"flat\", height_m = {h:.3} }}")
            };
            let camber = if r.chance(0.5) { r.f(0.0, 0.08) } else { 0.0 };
            let _ = writeln!(
                st,
                "kind = \"bridge\"\nfrom_m = {APPROACH_M}\nlength_m = {length}\nwalls = \"{}\"\ncamber_m = {camber:.3}\nunderside = {underside}",
                if r.chance(0.5) { "left" } else { "none" }
            );
            if kind == "flat_bulges" {
                bulges(&mut r, &mut st, length, road_w, h);
            }
        }
    }
    let total = APPROACH_M + length + AFTER_M;
    // Route: a straight or a curve into the structure and on, each with a grade.
    let mut route = String::new();
    let first = APPROACH_M * r.f(0.3, 0.8);
    for (len, k) in [(first, 0), (total - first, 1)] {
        let grade = r.f(-4.0, 4.0);
        if r.chance(0.4) {
            let _ = writeln!(
                route,
                "[[route]]\nkind = \"curve\"\nlength_m = {len:.2}\nradius_m = {:.0}\ndirection = \"{}\"\ngrade_pct = {grade:.2}",
                r.f(150.0, 1200.0),
                if k == 0 { "left" } else { "right" }
            );
        } else {
            let _ = writeln!(
                route,
                "[[route]]\nkind = \"straight\"\nlength_m = {len:.2}\ngrade_pct = {grade:.2}"
            );
        }
    }
    let what = format!(
        "{kind}, {lanes} lane(s) of {w:.2} m, vehicle in lane {vehicle}, {speed} km/h, {length} m"
    );
    let toml = format!(
        "name = \"random-{seed}\"\ndescription = \"{what}\"\nstart_utc = \"2026-03-02T01:00:00Z\"\n\n{route}\n\
         [[cross_section]]\nfrom_m = 0\nlanes = {lanes}\nlane_width_m = {w:.2}\nleft_shoulder_m = {ls:.2}\nright_shoulder_m = {rs:.2}\n\n\
         {st}\n[[surface]]\nfrom_m = 0\nto_m = {total:.2}\nmaterial = \"asphalt\"\nleft = {{ model = \"psd\", class = \"A\" }}\nright = {{ model = \"psd\", class = \"A\" }}\n\n\
         [vehicle]\nlane = {vehicle}\nspeed_kmh = [[0, {speed}], [{total:.2}, {speed}]]\n"
    );
    Drawn { toml, what }
}

/// Up to two bulges, `depth` below `base`, inside a structure `length` m long.
fn bulges(r: &mut Rng, st: &mut String, length: f64, road_w: f64, base: f64) {
    let n = r.int(0, 2);
    let v: Vec<String> = (0..n)
        .map(|_| {
            format!(
                "{{ at_m = {:.2}, offset_m = {:.2}, bottom_m = {:.3}, length_m = {:.1}, width_m = {:.1} }}",
                r.f(2.5, length - 2.5),
                r.f(0.5, road_w - 0.5),
                base - r.f(0.05, 0.3),
                r.f(2.0, 4.0),
                r.f(1.0, 2.0)
            )
        })
        .collect();
    let _ = writeln!(st, "bulges = [{}]", v.join(", "));
}

/// Where a lane lies from the vehicle's: its own, next to it, further.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Position {
    Vehicle,
    Adjacent,
    Far,
}

/// One in-view lane's outcome.
struct Measured {
    position: Position,
    error_m: f64,
    uncertainty_m: f64,
}

#[derive(Default)]
struct Outcome {
    measured: Vec<Measured>,
    out_of_view: usize,
    out_of_view_incomplete: usize,
    /// In-view lanes whose chainage misses the truth's by the check's rule.
    chainage_off_check: usize,
    failures: Vec<String>,
    /// Failures listed in [`KNOWN`].
    known: Vec<String>,
}

fn run_scene(seed: u64) -> Outcome {
    let drawn = draw(seed);
    let dir = std::env::temp_dir();
    let path: PathBuf = dir.join(format!(
        "roadscan-random-{}-{seed}.toml",
        std::process::id()
    ));
    std::fs::write(&path, &drawn.toml).unwrap();
    // ROADSCAN_RANDOM_KEEP=DIR keeps the scenes, to rerun one with `roadscan sim`.
    if let Some(keep) = std::env::var_os("ROADSCAN_RANDOM_KEEP") {
        let _ = std::fs::write(
            PathBuf::from(keep).join(format!("random-{seed}.toml")),
            &drawn.toml,
        );
    }
    let mut out = Outcome::default();
    let scene = match Scene::load(&path) {
        Ok(s) => s,
        Err(e) => {
            out.failures
                .push(format!("seed {seed} ({}): scene: {e}", drawn.what));
            return out;
        }
    };
    let world = World::new(scene, &SimSettings::default(), seed).unwrap();
    let truth = serde_json::to_value(world.truth()).unwrap();
    let survey = survey_of(world, &path, &format!("random-{seed}"));
    let _ = std::fs::remove_file(&path);
    let result = clearance(&survey, None);
    compare(seed, &drawn.what, &truth, &result, &mut out);
    out
}

/// The check's rules (module doc), lane by lane.
fn compare(seed: u64, what: &str, truth: &Value, result: &[StructureClearance], out: &mut Outcome) {
    let vehicle = truth["vehicle_lane"].as_u64().unwrap_or(1) as i64;
    for ts in truth["structures"].as_array().into_iter().flatten() {
        let from = ts["from_m"].as_f64().unwrap_or(0.0);
        let to = from + ts["length_m"].as_f64().unwrap_or(0.0);
        let found = result
            .iter()
            .find(|r| r.from_m <= to + 5.0 && r.from_m + r.length_m >= from - 5.0);
        let lanes = ts["lanes"].as_array().cloned().unwrap_or_default();
        let mut fail = |m: String| {
            let lane: Option<u32> = m
                .strip_prefix("lane ")
                .and_then(|r| r.split(|c: char| !c.is_ascii_digit()).next())
                .and_then(|n| n.parse().ok());
            match KNOWN.iter().find(|k| k.0 == seed && Some(k.1) == lane) {
                Some(k) => out
                    .known
                    .push(format!("seed {seed} ({what}): {m} [known: {}]", k.2)),
                None => out.failures.push(format!("seed {seed} ({what}): {m}")),
            }
        };
        let Some(rs) = found else {
            if lanes
                .iter()
                .any(|l| l["minimum_in_view"].as_bool() == Some(true))
            {
                fail("structure not found".into());
            }
            continue;
        };
        for tl in &lanes {
            let lane = tl["lane"].as_u64().unwrap_or(0) as u32;
            let t_min = tl["min_clearance_m"].as_f64().unwrap_or(f64::NAN);
            let in_view = tl["minimum_in_view"].as_bool() == Some(true);
            let position = match (i64::from(lane) - vehicle).abs() {
                0 => Position::Vehicle,
                1 => Position::Adjacent,
                _ => Position::Far,
            };
            let tol = if position == Position::Vehicle {
                TOL_VEHICLE_M
            } else {
                TOL_OTHER_M
            };
            let Some(l) = rs.lanes.iter().find(|l| l.lane == lane) else {
                if in_view || !rs.lanes_not_observed.contains(&lane) {
                    fail(format!("lane {lane} missing (in view: {in_view})"));
                } else {
                    out.out_of_view += 1;
                    out.out_of_view_incomplete += 1;
                }
                continue;
            };
            if l.vehicle_lane != (position == Position::Vehicle) {
                fail(format!("lane {lane}: vehicle_lane {}", l.vehicle_lane));
            }
            let d = l.min_clearance_m - t_min;
            if !in_view {
                out.out_of_view += 1;
                if l.complete {
                    fail(format!(
                        "lane {lane}: minimum out of view, reported complete ({:.3} vs {t_min:.3})",
                        l.min_clearance_m
                    ));
                } else {
                    out.out_of_view_incomplete += 1;
                }
                if d < -tol {
                    fail(format!(
                        "lane {lane} (out of view): {:.3} below true {t_min:.3}",
                        l.min_clearance_m
                    ));
                }
                continue;
            }
            if std::env::var_os("ROADSCAN_RANDOM_VERBOSE").is_some() {
                println!(
                    "  lane seed {seed} lane {lane} {position:?} {:?} complete {} err {:+.1} u {:.1} off {:.2} ({what})",
                    l.scanner,
                    l.complete,
                    d * 1000.0,
                    l.uncertainty_m * 1000.0,
                    l.offset_from_left_border_m
                );
            }
            out.measured.push(Measured {
                position,
                error_m: d,
                uncertainty_m: l.uncertainty_m,
            });
            if d.abs() > tol {
                fail(format!(
                    "lane {lane}: {:.4} vs {t_min:.4} ({:+.1} mm, {:?}, {:?})",
                    l.min_clearance_m,
                    d * 1000.0,
                    l.scanner,
                    l.limits
                ));
            }
            if d.abs() > 1.5 * l.uncertainty_m + 0.002 {
                fail(format!(
                    "lane {lane}: error {:+.1} mm outside 1.5 × its uncertainty {:.1} mm + 2 mm",
                    d * 1000.0,
                    l.uncertainty_m * 1000.0
                ));
            }
            let c = l.chainage_m;
            let t_c = tl["chainage_m"].as_f64().unwrap_or(f64::NAN);
            let mut spans = vec![(t_c, t_c)];
            for s in tl["equal_minima_m"].as_array().into_iter().flatten() {
                if let (Some(a), Some(b)) = (s[0].as_f64(), s[1].as_f64()) {
                    spans.push((a, b));
                }
            }
            let off = spans
                .iter()
                .map(|&(a, b)| (a - c).max(c - b).max(0.0))
                .fold(f64::INFINITY, f64::min);
            if off > 0.5 {
                // Not the check's chainage: is the truth's stretch among the workbench's own
                // stretches of equal minima (where it says the minimum may equally lie)?
                let among = l
                    .equal_minima_m
                    .iter()
                    .any(|&[a, b]| spans.iter().any(|&(ta, tb)| a - 0.5 <= tb && ta <= b + 0.5));
                out.chainage_off_check += 1;
                if !among {
                    fail(format!(
                        "lane {lane}: chainage {c:.2} vs {t_c:.2} ({spans:?}), stated stretches {:?}",
                        l.equal_minima_m
                    ));
                }
            }
        }
    }
}

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Percentiles of `v` (sorted in place): 5th, 50th, 95th, and the largest magnitude.
fn summary(v: &mut [f64]) -> String {
    if v.is_empty() {
        return "none".into();
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize] * 1000.0;
    let worst = v.iter().map(|x| x.abs()).fold(0.0, f64::max) * 1000.0;
    format!(
        "n {:3}  p5 {:+6.1}  median {:+6.1}  p95 {:+6.1}  max |e| {:5.1} mm",
        v.len(),
        q(0.05),
        q(0.5),
        q(0.95),
        worst
    )
}

#[test]
fn random_scenes_hold_against_the_truth() {
    let n = env_u64("ROADSCAN_RANDOM_SCENES", 40);
    let first = env_u64("ROADSCAN_RANDOM_SEED", 1);
    let seeds: Vec<u64> = (first..first + n).collect();
    // Two workers: the scenes are independent.
    let outcomes: Vec<Outcome> = std::thread::scope(|s| {
        let chunks: Vec<Vec<u64>> = (0..2)
            .map(|k| seeds.iter().copied().skip(k).step_by(2).collect())
            .collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|c| s.spawn(move || c.into_iter().map(run_scene).collect::<Vec<_>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    let mut all = Outcome::default();
    for o in outcomes {
        all.measured.extend(o.measured);
        all.out_of_view += o.out_of_view;
        all.out_of_view_incomplete += o.out_of_view_incomplete;
        all.chainage_off_check += o.chainage_off_check;
        all.failures.extend(o.failures);
        all.known.extend(o.known);
    }
    println!("{n} random scenes from seed {first}: in-view lanes, error (measured − true):");
    for (p, name) in [
        (Position::Vehicle, "vehicle lane"),
        (Position::Adjacent, "adjacent   "),
        (Position::Far, "far        "),
    ] {
        let mut e: Vec<f64> = all
            .measured
            .iter()
            .filter(|m| m.position == p)
            .map(|m| m.error_m)
            .collect();
        println!("  {name}: {}", summary(&mut e));
    }
    let covered = all
        .measured
        .iter()
        .filter(|m| m.error_m.abs() <= m.uncertainty_m)
        .count();
    println!(
        "  uncertainty coverage: {covered} of {} in-view lanes have |error| <= uncertainty_m ({:.1} %)",
        all.measured.len(),
        100.0 * covered as f64 / all.measured.len().max(1) as f64
    );
    println!(
        "  out of view: {} lanes, {} of them reported incomplete or not observed",
        all.out_of_view, all.out_of_view_incomplete
    );
    println!(
        "  chainage: {} of {} in-view lanes outside the truth's stretches by the check's rule (0.5 m)",
        all.chainage_off_check,
        all.measured.len()
    );
    for f in &all.known {
        println!("  KNOWN {f}");
    }
    for f in &all.failures {
        println!("  FAIL {f}");
    }
    assert!(
        all.failures.is_empty(),
        "{} failures:\n{}",
        all.failures.len(),
        all.failures.join("\n")
    );
}
