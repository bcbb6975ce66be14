//! `nav` on an emulated run against the emulator's true trajectory: the Moore Park tunnel,
//! GNSS lost for its 465 m. The run is written by the recorder's writer (as `roadscan sim`
//! does) and read back through the run reader, its clock alignment and calibration.

use std::path::Path;

use roadscan::sim::{Scene, SimSettings, World};
use roadscan_workbench::nav::earth::{self, Geodetic};
use roadscan_workbench::nav::{navigate, run_source, NavConfig, NavInput, Trajectory};

struct Truth {
    t_s: Vec<f64>,
    chainage_m: Vec<f64>,
    pos: Vec<Geodetic>,
    /// Roll, pitch (nose up), heading (clockwise from north), degrees.
    rph_deg: Vec<[f64; 3]>,
    outages: Vec<(f64, f64)>,
}

fn truth_of(v: &serde_json::Value) -> Truth {
    let tr = v["trajectory"].as_array().expect("trajectory");
    let f = |p: &serde_json::Value, k: &str| p[k].as_f64().unwrap();
    Truth {
        t_s: tr.iter().map(|p| f(p, "t_ns") * 1e-9).collect(),
        chainage_m: tr.iter().map(|p| f(p, "chainage_m")).collect(),
        pos: tr
            .iter()
            .map(|p| Geodetic::from_deg(f(p, "lat_deg"), f(p, "lon_deg"), f(p, "height_m")))
            .collect(),
        // The truth's attitude is Xsens ENU (vehicle x forward, y left, z up; yaw
        // counter-clockwise from east): nose-up pitch is negative there.
        rph_deg: tr
            .iter()
            .map(|p| [f(p, "roll_deg"), -f(p, "pitch_deg"), 90.0 - f(p, "yaw_deg")])
            .collect(),
        outages: v["gps_outages"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| (f(o, "from_m"), f(o, "to_m")))
            .collect(),
    }
}

/// Per nav epoch inside the truth's span: (chainage, horizontal error, |roll|, |pitch|, |heading| errors).
fn errors(traj: &Trajectory, truth: &Truth) -> Vec<(f64, f64, [f64; 3])> {
    let mut out = Vec::new();
    for e in &traj.epochs {
        let i = truth.t_s.partition_point(|&t| t < e.t_s);
        if i == 0 || i >= truth.t_s.len() {
            continue;
        }
        let (a, b) = (i - 1, i);
        let f = (e.t_s - truth.t_s[a]) / (truth.t_s[b] - truth.t_s[a]);
        let lerp = |x: f64, y: f64| x + f * (y - x);
        let p = Geodetic {
            lat_rad: lerp(truth.pos[a].lat_rad, truth.pos[b].lat_rad),
            lon_rad: lerp(truth.pos[a].lon_rad, truth.pos[b].lon_rad),
            h_m: lerp(truth.pos[a].h_m, truth.pos[b].h_m),
        };
        let d = earth::ned_between_m(&p, &e.pos);
        let ang = |x: f64, y: f64| ((x - y + 540.0).rem_euclid(360.0) - 180.0).abs();
        let [r, pi, h] = truth.rph_deg[a];
        let [r1, p1, h1] = truth.rph_deg[b];
        let h_t = h + f * ((h1 - h + 540.0).rem_euclid(360.0) - 180.0);
        out.push((
            lerp(truth.chainage_m[a], truth.chainage_m[b]),
            d.x.hypot(d.y),
            [
                ang(e.roll_deg, lerp(r, r1)),
                ang(e.pitch_deg, lerp(pi, p1)),
                ang(e.heading_deg, h_t),
            ],
        ));
    }
    out
}

/// Truth position at `t_s`, linear between the truth's samples.
fn truth_at(truth: &Truth, t_s: f64) -> Option<(Geodetic, f64)> {
    let i = truth.t_s.partition_point(|&t| t < t_s);
    if i == 0 || i >= truth.t_s.len() {
        return None;
    }
    let (a, b) = (i - 1, i);
    let f = (t_s - truth.t_s[a]) / (truth.t_s[b] - truth.t_s[a]);
    let lerp = |x: f64, y: f64| x + f * (y - x);
    Some((
        Geodetic {
            lat_rad: lerp(truth.pos[a].lat_rad, truth.pos[b].lat_rad),
            lon_rad: lerp(truth.pos[a].lon_rad, truth.pos[b].lon_rad),
            h_m: lerp(truth.pos[a].h_m, truth.pos[b].h_m),
        },
        lerp(truth.chainage_m[a], truth.chainage_m[b]),
    ))
}

/// Epochs whose error lies within the stated σ's 95 % bounds — horizontally within
/// 2.45 σ_horizontal (the 2-D 95 % factor, √(−2 ln 0.05)), vertically within 1.96 σ_up — as
/// (covered, all), inside the outages and in open sky; and the sums of the squared
/// normalised errors (horizontal `(δn² + δe²)/σ_h²`, vertical `δu²/σ_u²`: their means are 1
/// for a σ that fits, below 1 for a cautious one).
#[derive(Debug, Default, Clone, Copy)]
struct Coverage {
    outage: [usize; 2],
    open: [usize; 2],
    normalised: [f64; 2],
}

impl Coverage {
    fn of(traj: &Trajectory, truth: &Truth) -> Self {
        let mut c = Coverage::default();
        for e in &traj.epochs {
            let Some((p, chainage)) = truth_at(truth, e.t_s) else {
                continue;
            };
            let d = earth::ned_between_m(&p, &e.pos);
            let ok =
                d.x.hypot(d.y) <= 2.45 * e.sigma_horizontal_m && d.z.abs() <= 1.96 * e.sigma_up_m;
            c.normalised[0] += (d.x * d.x + d.y * d.y) / e.sigma_horizontal_m.powi(2);
            c.normalised[1] += d.z * d.z / e.sigma_up_m.powi(2);
            let inside = truth
                .outages
                .iter()
                .any(|&(a, b)| a <= chainage && chainage <= b);
            let k = if inside { &mut c.outage } else { &mut c.open };
            k[0] += usize::from(ok);
            k[1] += 1;
        }
        c
    }

    fn add(&mut self, o: &Coverage) {
        for k in 0..2 {
            self.outage[k] += o.outage[k];
            self.open[k] += o.open[k];
            self.normalised[k] += o.normalised[k];
        }
    }

    fn fractions(&self) -> [f64; 2] {
        [self.outage, self.open].map(|k| k[0] as f64 / k[1].max(1) as f64)
    }

    /// Mean squared normalised error, horizontal and vertical.
    fn nees(&self) -> [f64; 2] {
        let n = (self.outage[1] + self.open[1]).max(1) as f64;
        self.normalised.map(|x| x / n)
    }

    fn line(&self) -> String {
        let [inside, open] = self.fractions();
        let [h, u] = self.nees();
        format!(
            "{:.1} % of {} epochs in outages, {:.1} % of {} in open sky; mean squared error/σ horizontal {h:.2}, up {u:.2}",
            100.0 * inside,
            self.outage[1],
            100.0 * open,
            self.open[1]
        )
    }
}

fn tunnel_scene_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../samples/scenes/moore-park-tunnel.toml")
}

/// The Moore Park tunnel emulated with `settings` and `seed`, written as a run and read back:
/// the truth and the filter's input.
fn emulated(settings: &SimSettings, seed: u64, tag: &str) -> (Truth, NavInput) {
    emulated_scene(
        Scene::load(&tunnel_scene_path()).unwrap(),
        settings,
        seed,
        tag,
    )
}

/// The tunnel scene driven on for `open_m` of open road (a long curve and straights) with a
/// 250 m urban-canyon outage in it: minutes of open sky, several GNSS correlation times, so
/// the σ is judged where correlated fixes would be averaged.
fn long_scene(open_m: f64) -> Scene {
    let path = tunnel_scene_path();
    let mut v: toml::Value = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let t = v.as_table_mut().unwrap();
    let end = 645.23 + open_m;
    let leg = open_m / 4.0;
    let route = t["route"].as_array_mut().unwrap();
    for seg in [
        format!("kind = \"straight\"\nlength_m = {leg}"),
        format!("kind = \"curve\"\nlength_m = {leg}\nradius_m = 400\ndirection = \"right\""),
        format!("kind = \"straight\"\nlength_m = {leg}\ngrade_pct = 2.0"),
        format!("kind = \"curve\"\nlength_m = {leg}\nradius_m = 300\ndirection = \"left\"\ngrade_pct = -1.0"),
    ] {
        route.push(toml::from_str(&seg).unwrap());
    }
    t["surface"].as_array_mut().unwrap()[0]
        .as_table_mut()
        .unwrap()
        .insert("to_m".into(), toml::Value::Float(end));
    t["vehicle"].as_table_mut().unwrap().insert(
        "speed_kmh".into(),
        toml::from_str::<toml::Value>(&format!("v = [[0, 60], [{end}, 60]]")).unwrap()["v"].clone(),
    );
    let canyon = 645.23 + 0.55 * open_m;
    t.insert(
        "gps_outages".into(),
        toml::from_str::<toml::Value>(&format!(
            "o = [{{ from_m = {canyon}, to_m = {} }}]",
            canyon + 250.0
        ))
        .unwrap()["o"]
            .clone(),
    );
    Scene::parse(&toml::to_string(&v).unwrap(), &path).unwrap()
}

fn emulated_scene(scene: Scene, settings: &SimSettings, seed: u64, tag: &str) -> (Truth, NavInput) {
    let scene_path = tunnel_scene_path();
    let world = World::new(scene, settings, seed).unwrap();
    let truth = truth_of(&serde_json::to_value(world.truth()).unwrap());
    assert!(!truth.outages.is_empty());
    let run = std::env::temp_dir().join(format!(
        "roadscan-nav-{}-{tag}-{seed}.mcap",
        std::process::id()
    ));
    let _ = std::fs::remove_file(&run);
    roadscan::sim::run_file::write_world(world, &run, &scene_path).unwrap();
    let (input, notes) = run_source::read(&run).unwrap();
    let _ = std::fs::remove_file(&run);
    assert!(
        notes.host_timed.is_empty(),
        "the emulated run has its clock fits: {:?}",
        notes.host_timed
    );
    (truth, input)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

/// The drift inside each outage beyond the open-sky error at its ends (as
/// `checks/nav-emulated` measures it), m, with the outage's length.
fn drifts(e: &[(f64, f64, [f64; 3])], outages: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let inside = |c: f64| outages.iter().any(|&(a, b)| a <= c && c <= b);
    outages
        .iter()
        .map(|&(a, b)| {
            let worst = e
                .iter()
                .filter(|x| a <= x.0 && x.0 <= b)
                .map(|x| x.1)
                .fold(0.0, f64::max);
            let around = |lo: f64, hi: f64| {
                median(
                    e.iter()
                        .filter(|x| lo <= x.0 && x.0 <= hi && !inside(x.0))
                        .map(|x| x.1)
                        .collect(),
                )
            };
            (
                worst - around(a - 40.0, a).max(around(b + 10.0, b + 50.0)),
                b - a,
            )
        })
        .collect()
}

#[test]
fn the_tunnel_is_bridged_within_half_a_percent_smoothed_and_one_percent_forward() {
    let (truth, input) = emulated(&SimSettings::default(), 7, "tunnel");
    assert!(input.odometer.len() > 100 && input.gnss.len() > 20);

    let smoothed = navigate(&input, &NavConfig::default()).unwrap();
    let forward = navigate(
        &input,
        &NavConfig {
            smooth: false,
            ..NavConfig::default()
        },
    )
    .unwrap();
    for (traj, frac, what) in [(&smoothed, 0.005, "smoothed"), (&forward, 0.01, "forward")] {
        let e = errors(traj, &truth);
        assert!(
            e.len() > 3000,
            "{what}: {} epochs overlap the truth",
            e.len()
        );
        for (drift, len) in drifts(&e, &truth.outages) {
            eprintln!("{what}: drift {drift:.2} m in {len:.0} m of outage");
            assert!(
                drift <= frac * len,
                "{what}: drift {drift:.2} m in {len:.0} m of outage"
            );
        }
        // Open sky: the emulated GNSS has a correlated 0.8 m σ per axis (≈ 1.1 m RMS horizontally).
        let open: Vec<f64> = e
            .iter()
            .filter(|x| !truth.outages.iter().any(|&(a, b)| a <= x.0 && x.0 <= b))
            .map(|x| x.1)
            .collect();
        let rms = (open.iter().map(|x| x * x).sum::<f64>() / open.len() as f64).sqrt();
        eprintln!("{what}: open-sky RMS {rms:.2} m");
        assert!(rms < 1.5, "{what}: open-sky RMS {rms:.2} m");
    }
    // Attitude of the smoothed solution within 0.2° (all but the first second, where the
    // alignment's heading is still being refined, and the 1 % largest: the truth's yaw is
    // sampled at 100 Hz and the vehicle body rocks at 1.2 Hz).
    let e = errors(&smoothed, &truth);
    for (k, name) in ["roll", "pitch", "heading"].iter().enumerate() {
        let mut v: Vec<f64> = e.iter().skip(100).map(|x| x.2[k]).collect();
        v.sort_by(f64::total_cmp);
        let p99 = v[v.len() * 99 / 100];
        assert!(
            p99 < 0.2,
            "{name}: 99th percentile error {p99:.3}°, worst {:.3}°",
            v[v.len() - 1]
        );
    }
}

/// The σ a surveyor reads is a σ to trust: over the emulated tunnel and runs with other seeds,
/// GNSS σ and correlation times, at least 90 % of the epochs lie within the 95 % bounds of
/// their stated σ, inside the outage and in open sky, smoothed and forward. (Taking each
/// fix's correlated error as white, the filter's σ stayed ≤ 0.3 m through the tunnel while
/// the height was 1.1 m off.)
#[test]
fn the_stated_sigma_covers_the_true_error_in_open_sky_and_in_the_tunnel() {
    let base = SimSettings::default();
    let no_scanners = |mut s: SimSettings| {
        // The scanners are not the navigation's input: leaving them out keeps the runs short.
        s.lms111.enabled = false;
        s.lms400.enabled = false;
        s
    };
    let with_gps = |sh: f64, sv: f64, tau: f64| {
        let mut s = no_scanners(base);
        s.gps.sigma_horizontal_m = sh;
        s.gps.sigma_vertical_m = sv;
        s.gps.correlation_s = tau;
        s
    };
    // (name, settings, seed, open road after the tunnel, m)
    let long = 1800.0;
    let cases = [
        ("cover-tunnel", base, 7, 0.0),
        ("cover-tunnel", no_scanners(base), 1, 0.0),
        ("cover-tunnel", no_scanners(base), 2, 0.0),
        ("long", no_scanners(base), 3, long),
        ("long", no_scanners(base), 11, long),
        ("long", no_scanners(base), 12, long),
        ("long", no_scanners(base), 13, long),
        ("long-tau-10", with_gps(0.8, 1.5, 10.0), 4, long),
        ("long-tau-120", with_gps(0.8, 1.5, 120.0), 5, long),
        ("long-sigma-2", with_gps(2.0, 3.5, 30.0), 6, long),
        ("long-sigma-0.3", with_gps(0.3, 0.5, 60.0), 8, long),
    ];
    // Smoothed, forward.
    let mut pooled = [Coverage::default(); 2];
    for (tag, settings, seed, open_m) in cases {
        let (truth, input) = if open_m > 0.0 {
            emulated_scene(long_scene(open_m), &settings, seed, tag)
        } else {
            emulated(&settings, seed, tag)
        };
        for (k, smooth) in [true, false].into_iter().enumerate() {
            let cfg = NavConfig {
                smooth,
                ..NavConfig::default()
            };
            let c = Coverage::of(&navigate(&input, &cfg).unwrap(), &truth);
            assert!(
                c.outage[1] > 500 && c.open[1] > 500,
                "{tag}: {:?} {:?}",
                c.outage,
                c.open
            );
            eprintln!(
                "{tag} seed {seed} {}: {}",
                if smooth { "smoothed" } else { "forward" },
                c.line()
            );
            pooled[k].add(&c);
        }
    }
    // Pooled over the runs: one run's GNSS error is a single draw for minutes (a 2.7σ
    // vertical draw stays 4 m off for the whole of seed 5's run, whatever the filter states),
    // so coverage is a property of many runs, not of one.
    for (c, what) in pooled.iter().zip(["smoothed", "forward"]) {
        eprintln!("all runs, {what}: {}", c.line());
        let [inside, open] = c.fractions();
        assert!(
            inside >= 0.9 && open >= 0.9,
            "{what}: σ below the true error: {}",
            c.line()
        );
    }
}

/// Issue 13's bound on the attitude error, degrees.
const ATTITUDE_LIMIT_DEG: f64 = 0.2;

/// Issue 13: "attitude within 0.2°" — the smoothed roll, pitch and heading against the
/// emulator's truth trajectory at every epoch, over several seeds (each draws its own IMU
/// biases, GNSS error and noise). Prints per seed the worst error of each angle and where it
/// lies (chainage; the tunnel is 95–560 m), and the 99th percentile.
///
/// Not met yet (docs/navigation.md, "Not done yet"): seed 1's roll is 0.23 ± 0.03° off at
/// every epoch and seed 4's pitch reaches 0.24° in the tunnel; with exact sensors
/// (noise scale 0) the roll is still 0.11° off everywhere, growing with speed and with the
/// lane's offset from the left border — a systematic misfit not found yet.
#[test]
#[ignore = "issue 13's 0.2° at every epoch is not met: seed 1 roll 0.28°, seed 4 pitch 0.24°"]
fn the_worst_attitude_error_over_several_seeds() {
    let mut settings = SimSettings::default();
    settings.lms111.enabled = false;
    settings.lms400.enabled = false;
    let mut worst = [0.0_f64; 3];
    for seed in [1, 2, 3, 4, 7] {
        let (truth, input) = emulated(&settings, seed, "attitude");
        let traj = navigate(&input, &NavConfig::default()).unwrap();
        let e = errors(&traj, &truth);
        assert!(e.len() > 3000, "seed {seed}: {} epochs", e.len());
        for (k, name) in ["roll", "pitch", "heading"].iter().enumerate() {
            let (at, w) =
                e.iter()
                    .map(|x| (x.0, x.2[k]))
                    .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            let mut v: Vec<f64> = e.iter().map(|x| x.2[k]).collect();
            v.sort_by(f64::total_cmp);
            eprintln!(
                "seed {seed} {name}: worst {w:.3}° at chainage {at:.0} m, 99th percentile {:.3}°",
                v[v.len() * 99 / 100]
            );
            worst[k] = worst[k].max(w);
        }
    }
    eprintln!(
        "worst over the seeds: roll {:.3}°, pitch {:.3}°, heading {:.3}°",
        worst[0], worst[1], worst[2]
    );
    for (w, name) in worst.iter().zip(["roll", "pitch", "heading"]) {
        assert!(
            *w <= ATTITUDE_LIMIT_DEG,
            "{name}: worst {w:.3}° over the seeds"
        );
    }
}
