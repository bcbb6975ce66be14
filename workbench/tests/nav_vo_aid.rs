//! The visual-odometry aid of `nav` (`nav RUN --vo`) on synthetic drives whose truth is known
//! exactly: a poor gyro (bias 0.2 °/s 1σ per axis, a consumer MEMS part) and a long GNSS
//! outage with curves. Visual odometry's turns between frames 0.1 s apart are made from the
//! true heading change plus the aid's stated noise (σ = `VO_ROTATION_SIGMA_RAD` per axis);
//! the filter must then hold the heading and the track better than with the gyro alone, and
//! a turn made wrong on purpose must be refused by the gate.

use crate::nav_synthetic;

use nav_synthetic::{drive, horizontal_errors, worst_in, Errors, Leg, Rng, TrueState};
use roadscan_workbench::nav::earth::Geodetic;
use roadscan_workbench::nav::vo_aid::{VoTurn, VO_ROTATION_SIGMA_RAD};
use roadscan_workbench::nav::{navigate, NavConfig, Trajectory};

/// Exposure interval of the synthetic camera, s (10 Hz, the emulator's default camera).
const FRAME_S: f64 = 0.1;

fn heading_at(truth: &[TrueState], t: f64) -> f64 {
    let i = truth.partition_point(|s| s.t_s < t).min(truth.len() - 1);
    truth[i].heading_rad
}

/// Turns over `[from, to]`: the true heading change of each 0.1 s pair (a level drive turns
/// about the down axis: FRD z = Δheading) plus N(0, σ) on every axis.
fn turns(truth: &[TrueState], from: f64, to: f64, rng: &mut Rng) -> Vec<VoTurn> {
    let mut out = Vec::new();
    let mut t0 = from;
    while t0 + FRAME_S <= to {
        let t1 = t0 + FRAME_S;
        let d = (heading_at(truth, t1) - heading_at(truth, t0) + std::f64::consts::PI)
            .rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        let s = VO_ROTATION_SIGMA_RAD;
        out.push(VoTurn {
            t0_s: t0,
            t1_s: t1,
            rotation_frd_rad: [s * rng.normal(), s * rng.normal(), d + s * rng.normal()],
            sigma_rad: s,
        });
        t0 = t1;
    }
    out
}

/// Worst |heading error| over `[a, b]`, degrees.
fn worst_heading(traj: &Trajectory, truth: &[TrueState], a: f64, b: f64) -> f64 {
    traj.epochs
        .iter()
        .filter(|e| e.t_s >= a && e.t_s <= b)
        .map(|e| {
            let d = e.heading_deg - heading_at(truth, e.t_s).to_degrees();
            ((d + 540.0).rem_euclid(360.0) - 180.0).abs()
        })
        .fold(0.0, f64::max)
}

fn curvy_legs() -> Vec<Leg> {
    let leg = |duration_s, yaw_deg_s: f64| Leg {
        duration_s,
        accel_mps2: 0.0,
        yaw_rate_rad_s: yaw_deg_s.to_radians(),
    };
    vec![
        leg(40.0, 0.0),
        leg(15.0, 3.0),
        leg(20.0, 0.0),
        leg(20.0, -4.0),
        leg(25.0, 0.0),
        leg(15.0, 2.5),
        leg(25.0, 0.0),
    ]
}

#[test]
fn vo_turns_hold_the_heading_of_a_poor_gyro_through_a_two_minute_outage() {
    let errors = Errors {
        gyro_bias_rad_s: 0.2_f64.to_radians(),
        ..Errors::default()
    };
    let outage = (40.0, 160.0);
    let cfg = NavConfig {
        outages: vec![outage],
        smooth: false,
        ..NavConfig::default()
    };
    let (mut gain_heading, mut gain_track) = (Vec::new(), Vec::new());
    for seed in 1..=4 {
        let start = Geodetic::from_deg(-33.9, 151.2, 40.0);
        let mut d = drive(start, 0.6, 15.0, &curvy_legs(), &errors, seed);
        let plain = navigate(&d.input, &cfg).expect("navigates");
        let mut rng = Rng::new(100 + seed);
        d.input.vo_turns = turns(&d.truth, outage.0 - 1.0, outage.1, &mut rng);
        let aided = navigate(&d.input, &cfg).expect("navigates");
        assert!(
            aided.counts.vo_turn > 1000 && aided.counts.vo_refused < aided.counts.vo_turn / 50,
            "seed {seed}: {:?}",
            aided.counts
        );
        let h = [&plain, &aided].map(|t| worst_heading(t, &d.truth, outage.0, outage.1));
        let p =
            [&plain, &aided].map(|t| worst_in(&horizontal_errors(t, &d.truth), outage.0, outage.1));
        eprintln!(
            "seed {seed}: worst heading {:.2}° → {:.2}° with VO, worst horizontal {:.2} m → {:.2} m",
            h[0], h[1], p[0], p[1]
        );
        // The aid's heading is bounded by the VO's own random walk over the outage:
        // σ·√(pairs) = 0.05°·√1200 ≈ 1.7°; 3σ.
        assert!(h[1] < 5.2, "seed {seed}: heading {:.2}° with VO", h[1]);
        gain_heading.push(h[0] / h[1].max(1e-3));
        gain_track.push(p[0] / p[1].max(1e-3));
    }
    // Over the seeds the aided filter is the better one: on three of four at least, and by
    // a fifth in the geometric mean (the VO's own random walk, comparable to this gyro's
    // drift after 40 s of GNSS, bounds what it can add).
    let geomean = |g: &[f64]| (g.iter().map(|x| x.ln()).sum::<f64>() / g.len() as f64).exp();
    let better = |g: &[f64]| g.iter().filter(|&&x| x > 1.0).count();
    assert!(
        geomean(&gain_heading) > 1.2
            && geomean(&gain_track) > 1.2
            && better(&gain_heading) >= 3
            && better(&gain_track) >= 3,
        "heading gains {gain_heading:?}, track gains {gain_track:?}"
    );
}

#[test]
fn a_wrong_turn_is_refused_by_the_gate() {
    let start = Geodetic::from_deg(-33.9, 151.2, 40.0);
    let d0 = drive(start, 0.6, 15.0, &curvy_legs(), &Errors::default(), 9);
    let outage = (40.0, 160.0);
    let cfg = NavConfig {
        outages: vec![outage],
        smooth: false,
        ..NavConfig::default()
    };
    let mut d = d0;
    let mut rng = Rng::new(5);
    let mut t = turns(&d.truth, outage.0, outage.1, &mut rng);
    // Ten pairs read 5° of yaw that the vehicle did not turn (a mismatched pose).
    for v in t.iter_mut().skip(300).step_by(60).take(10) {
        v.rotation_frd_rad[2] += 5_f64.to_radians();
    }
    d.input.vo_turns = t;
    let traj = navigate(&d.input, &cfg).expect("navigates");
    assert!(
        traj.counts.vo_refused >= 10,
        "{:?}: the wrong turns were fused",
        traj.counts
    );
}
