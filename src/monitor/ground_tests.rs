use super::*;
use crate::monitor::testscan::{points, road, seg};

fn cfg() -> GroundConfig {
    GroundConfig::default()
}

#[test]
fn line_through_fit_and_distance_are_consistent() {
    let l = Line2::through((0.0, 1.0), (2.0, 2.0)).unwrap();
    assert!((l.gradient().unwrap() - 0.5).abs() < 1e-12);
    assert!((l.height_at(4.0).unwrap() - 3.0).abs() < 1e-12);
    // (0, 2) lies 1 m above the line vertically: 1/√(1+k²) perpendicular.
    let d = l.signed_distance(0.0, 2.0);
    assert!((d - 1.0 / 1.25_f64.sqrt()).abs() < 1e-12);
    let fit = Line2::fit([(0.0, 1.0), (1.0, 1.5), (2.0, 2.0), (3.0, 2.5)].into_iter()).unwrap();
    assert!((fit.gradient().unwrap() - 0.5).abs() < 1e-12);
    let v = Line2::through((1.0, 0.0), (1.0, 1.0)).unwrap();
    assert_eq!(v.height_at(0.0), None);
    assert!((l.angle_to_deg(&v) - (90.0 - 0.5_f64.atan().to_degrees())).abs() < 1e-9);
    let (y, z) = l.intersection(&v).unwrap();
    assert!((y - 1.0).abs() < 1e-12 && (z - 1.5).abs() < 1e-12);
}

#[test]
fn flat_road_between_kerbs_is_found_with_its_terminals() {
    let pts = points(&road(-5.0, 4.0, 0.15), 0.012, 1);
    let mut s = GroundScratch::default();
    let g = fit_ground(&pts, &cfg(), 0.0, &mut s).unwrap();
    assert!(g.line.height_at(0.0).unwrap().abs() < 0.005, "{g:?}");
    assert!(g.line.gradient().unwrap().abs() < 0.002);
    // Terminals are the outermost road points: within one beam spacing of the kerbs.
    assert!(g.right_y_m > -5.0 && g.right_y_m < -4.7, "{g:?}");
    assert!(g.left_y_m < 4.0 && g.left_y_m > 3.8, "{g:?}");
    assert!(g.rms_m > 0.005 && g.rms_m < 0.02);
}

#[test]
fn crossfall_is_measured() {
    // 3 % crossfall falling to the right.
    let segs = vec![seg((-8.0, -0.24), (8.0, 0.24), 0.08)];
    let pts = points(&segs, 0.0, 2);
    let mut s = GroundScratch::default();
    let g = fit_ground(&pts, &cfg(), 0.0, &mut s).unwrap();
    assert!((g.line.gradient().unwrap() - 0.03).abs() < 1e-6, "{g:?}");
}

#[test]
fn a_median_curb_splits_the_carriageways_and_the_vehicle_side_wins() {
    // Divided highway: the vehicle's carriageway −4…4 m, a 1.04 × 0.26 m median curb
    // [thesis Fig. 4.2] at −5.04…−4 m, the other carriageway beyond.
    let segs = vec![
        seg((-12.0, 0.0), (-5.04, 0.0), 0.08),
        seg((-5.04, 0.0), (-5.04, 0.26), 0.3),
        seg((-5.04, 0.26), (-4.0, 0.26), 0.3),
        seg((-4.0, 0.26), (-4.0, 0.0), 0.3),
        seg((-4.0, 0.0), (4.0, 0.0), 0.08),
        seg((4.0, 0.0), (4.0, 0.15), 0.2),
        seg((4.0, 0.15), (6.0, 0.15), 0.2),
    ];
    let pts = points(&segs, 0.012, 3);
    let mut s = GroundScratch::default();
    let g = fit_ground(&pts, &cfg(), 0.0, &mut s).unwrap();
    assert!(g.right_y_m > -4.0 && g.right_y_m < -3.8, "{g:?}");
    assert!(g.left_y_m < 4.0 && g.left_y_m > 3.8, "{g:?}");
    let raised: Vec<_> = s
        .segments
        .iter()
        .filter(|x| x.kind == SegmentKind::Raised)
        .collect();
    assert_eq!(raised.len(), 1, "{:?}", s.segments);
    assert!((raised[0].mean_height_m - 0.26).abs() < 0.03);
    assert!(raised[0].from_y_m > -5.1 && raised[0].to_y_m < -3.95);
}

#[test]
fn a_pothole_and_a_bump_stay_inside_the_road() {
    let segs = vec![
        seg((-8.0, 0.0), (-3.0, 0.0), 0.08),
        seg((-3.0, -0.12), (-2.7, -0.12), 0.08),
        seg((-2.7, 0.0), (2.0, 0.0), 0.08),
        seg((2.0, 0.1), (2.3, 0.1), 0.08),
        seg((2.3, 0.0), (8.0, 0.0), 0.08),
    ];
    let pts = points(&segs, 0.005, 4);
    let mut s = GroundScratch::default();
    let g = fit_ground(&pts, &cfg(), 0.0, &mut s).unwrap();
    assert!(g.right_y_m < -7.0 && g.left_y_m > 7.0, "{g:?}");
    let kinds: Vec<_> = s.segments.iter().map(|x| x.kind).collect();
    assert!(kinds.contains(&SegmentKind::Hole), "{kinds:?}");
    assert!(kinds.contains(&SegmentKind::Bump), "{kinds:?}");
}

#[test]
fn no_ground_when_nothing_is_below() {
    let segs = vec![seg((-5.0, 5.0), (5.0, 5.0), 0.3)];
    let pts = points(&segs, 0.0, 5);
    let mut s = GroundScratch::default();
    assert_eq!(fit_ground(&pts, &cfg(), 0.0, &mut s), None);
}

#[test]
fn the_sampler_is_deterministic_and_uniform_enough() {
    let mut a = SplitMix64::new(7);
    let mut b = SplitMix64::new(7);
    let mut hist = [0u32; 10];
    for _ in 0..10_000 {
        let x = a.below(10);
        assert_eq!(x, b.below(10));
        hist[x] += 1;
    }
    assert!(hist.iter().all(|&h| (900..1100).contains(&h)), "{hist:?}");
}

#[test]
fn a_wall_with_more_points_than_the_road_is_not_the_ground() {
    // Tunnel seen from beside a wall: the wall 0.6 m away fills the lower beams.
    let segs = vec![
        seg((-0.6, 6.0), (-0.6, 0.0), 0.4),
        seg((-0.6, 0.0), (4.0, 0.0), 0.08),
    ];
    let pts = points(&segs, 0.012, 8);
    let mut s = GroundScratch::default();
    let g = fit_ground(&pts, &cfg(), 0.0, &mut s).unwrap();
    assert!(g.line.gradient().unwrap().abs() < 0.01, "{g:?}");
}

#[test]
fn with_the_agreed_mount_the_lower_half_is_the_road_below_the_scanner() {
    use crate::monitor::cartesian::PolarScan;
    use crate::monitor::cartesian::{mounting_from_roll, to_vehicle, vehicle_from_scanner};
    use crate::monitor::testscan::cast;
    // LMS111 at y = +0.324 m, 2.3 m up, rolled 98° (docs/mounting.md): the left kerb 1.8 m to
    // its left is seen below the blind sector, a 4.5 m ceiling above the road is not ground.
    let mount = mounting_from_roll(0.324, 2.3, 98.0);
    let mut segs = road(-5.0, 2.1, 0.15);
    segs.push(seg((-8.0, 4.5), (8.0, 4.5), 0.3));
    let (r, rem) = cast(&segs, &mount, 0.0, 1);
    let scan = PolarScan {
        start_angle_deg: -45.0,
        step_deg: 0.5,
        ranges_m: &r,
        remission: &rem,
    };
    let mut pts = Vec::new();
    to_vehicle(&scan, &vehicle_from_scanner(&mount), &mut pts);
    assert!(
        pts.iter().any(|p| (p.z_m - 4.5).abs() < 1e-6),
        "the ceiling is scanned"
    );
    let mut s = GroundScratch::default();
    let g = fit_ground(&pts, &cfg(), 0.0, &mut s).unwrap();
    // Exact ranges; the foot of the kerb faces (within the 60 mm inlier distance) tilts the
    // refit by a few 0.1 mm: the same bounds as the upright flat-road test.
    assert!(g.line.height_at(0.0).unwrap().abs() < 0.005, "{g:?}");
    assert!(g.line.gradient().unwrap().abs() < 0.002, "{g:?}");
    // Terminals within a beam spacing (≤ 0.1 m at these ranges) of both kerbs.
    assert!(g.left_y_m < 2.1 && g.left_y_m > 2.0, "{g:?}");
    assert!(g.right_y_m > -5.0 && g.right_y_m < -4.8, "{g:?}");
}

#[test]
fn the_adaptive_sample_count_is_the_smallest_that_reaches_the_confidence() {
    // (1 − w²)^N is the chance that N two-point samples all hold an outlier (H&Z §4.7.1).
    for k in 1..100 {
        let w = f64::from(k) / 100.0;
        let n = samples_needed(w);
        let miss = |n: u32| (1.0 - w * w).powf(f64::from(n));
        assert!(miss(n) <= 1.0 - CONFIDENCE + 1e-12, "w {w}: {n} samples miss too often");
        assert!(n == 1 || miss(n - 1) > 1.0 - CONFIDENCE, "w {w}: {n} is not the fewest");
    }
    // Textbook figure at p = 0.99, ε = 0.5: 17 samples (H&Z Table 4.3, s = 2) — ours asks
    // for more at p = 0.999.
    assert!(samples_needed(0.5) > 17);
    assert_eq!(samples_needed(1.0), 1);
    assert_eq!(samples_needed(0.0), u32::MAX);
}

#[test]
fn the_one_pass_fit_keeps_its_precision_far_from_the_origin() {
    // Points on z = 0.02·y + 5, a kilometre out, moved ±1 mm along the line's normal in the
    // pattern + − − + (zero sum, and uncorrelated with the position along the line over
    // each four, so the total least-squares line is the true one).
    let (k, b): (f64, f64) = (0.02, 5.0);
    let norm = (1.0 + k * k).sqrt();
    let pts: Vec<(f64, f64)> = (0..200)
        .map(|i| {
            let y = 1000.0 + 0.05 * f64::from(i);
            let e = if i % 4 == 0 || i % 4 == 3 { 0.001 } else { -0.001 };
            (y - e * k / norm, k * y + b + e / norm)
        })
        .collect();
    let fit = Line2::fit(pts.iter().copied()).unwrap();
    assert!((fit.gradient().unwrap() - k).abs() < 1e-9, "{fit:?}");
    assert!((fit.height_at(1000.0).unwrap() - (k * 1000.0 + b)).abs() < 1e-9);
    assert_eq!(Line2::fit([(1.0, 2.0)].into_iter()), None);
}
