//! Reading a run in parallel batches gives what one sequential pass gives: the reference is
//! the same run read as a single batch (every scan through one monitor in file order). Only
//! the monitor's stripe tracks carry state between scans; the warm-up replay must make them
//! agree. And the result must not depend on the number of threads.

use std::path::Path;

use roadscan::sim::{Scene, SimSettings, World};
use roadscan_workbench::calibration::CalibrationChoice;
use roadscan_workbench::survey::{collect_run_with, CollectOptions, Survey};

fn run_of(scene: &str, tag: &str) -> std::path::PathBuf {
    let scene_path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../samples/scenes")
        .join(scene);
    let mut scene = Scene::load(&scene_path).unwrap();
    // Batching is about the scans: the camera (seconds a frame in a debug build) stays off.
    scene.camera = None;
    let world = World::new(scene, &SimSettings::default(), 2).unwrap();
    let run = std::env::temp_dir().join(format!(
        "roadscan-wb-batches-{}-{tag}.mcap",
        std::process::id()
    ));
    let _ = std::fs::remove_file(&run);
    roadscan::sim::run_file::write_world(world, &run, &scene_path).unwrap();
    run
}

fn read(run: &Path, batch_scans: usize) -> Survey {
    let options = CollectOptions {
        batch_scans,
        ..CollectOptions::default()
    };
    collect_run_with(run, &CalibrationChoice::default(), &options).unwrap()
}

#[test]
fn batches_agree_with_one_sequential_pass() {
    let run = run_of("urban-street.toml", "seq");
    let one = read(&run, usize::MAX);
    // 50 scans a batch: every batch boundary (and warm-ups longer than a batch) exercised.
    let many = read(&run, 50);
    let _ = std::fs::remove_file(&run);
    assert!(one.sections.len() > 500, "{}", one.sections.len());
    assert_eq!(one.sections.len(), many.sections.len());
    let (mut stripes, mut lines) = (0, 0);
    for (a, b) in one.sections.iter().zip(&many.sections) {
        assert_eq!(
            (
                a.t_ns,
                a.chainage_m,
                &a.ground,
                &a.right,
                &a.left,
                &a.overhead
            ),
            (
                b.t_ns,
                b.chainage_m,
                &b.ground,
                &b.right,
                &b.left,
                &b.overhead
            )
        );
        assert_eq!(a.stripes.len(), b.stripes.len(), "scan at {}", a.t_ns);
        for (x, y) in a.stripes.iter().zip(&b.stripes) {
            assert_eq!(
                (x.stripe, x.contrast, x.fade),
                (y.stripe, y.contrast, y.fade)
            );
            assert_eq!(x.is_line, y.is_line, "scan at {}", a.t_ns);
            assert!((x.likelihood - y.likelihood).abs() < 1e-6);
            stripes += 1;
            lines += usize::from(x.is_line);
        }
    }
    // Today's monitor finds few stripes in emulated runs (3 here, none a line), so this
    // checks the tracks only lightly; every other field is compared exactly.
    println!("{lines} lines of {stripes} stripes");
    assert!(
        stripes > 0,
        "no stripe at all: the comparison would be empty"
    );
    assert_eq!(one.lms400, many.lms400);
    assert_eq!(one.odometer, many.odometer);
    assert_eq!(one.events, many.events);
    assert_eq!(one.duration_s, many.duration_s);
    assert_eq!(
        (
            one.input.lms111_scans,
            one.input.lms400_scans,
            one.input.odometer_lines
        ),
        (
            many.input.lms111_scans,
            many.input.lms400_scans,
            many.input.odometer_lines
        )
    );
}

#[test]
fn one_thread_or_two_give_the_same_survey() {
    let run = run_of("steel-bridge.toml", "threads");
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let one = pool(1).install(|| read(&run, 100));
    let two = pool(2).install(|| read(&run, 100));
    let _ = std::fs::remove_file(&run);
    assert_eq!(one.sections, two.sections);
    assert_eq!(one.lms400, two.lms400);
    assert_eq!(one.odometer, two.odometer);
}
