//! The `clearance` and `road` verbs on bad input: a clear error naming the file, exit 1.

use std::process::Command;

fn run(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_roadscan-workbench"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_missing_run_and_a_file_that_is_not_a_run_are_named() {
    let (code, err) = run(&["clearance", "/nonexistent/run.mcap"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("/nonexistent/run.mcap"), "{err}");
    let junk = std::env::temp_dir().join(format!("roadscan-wb-junk-{}.mcap", std::process::id()));
    std::fs::write(&junk, b"this is not an MCAP file").unwrap();
    let (code, err) = run(&["road", junk.to_str().unwrap()]);
    let _ = std::fs::remove_file(&junk);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("not an MCAP run") && err.contains("roadscan-wb-junk"),
        "{err}"
    );
}

#[test]
fn a_required_clearance_must_be_a_height() {
    let (code, err) = run(&["clearance", "x.mcap", "--required=0"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--required"), "{err}");
}
