//! The product never depends on its emulator: no source file of the recorder, the sensors,
//! the run format, the monitor, the control socket, the console, IRI, profiles or the
//! workbench names `sim` (the emulator's module), except test modules at a file's end
//! (what `../shared/checks/foundations` part 7 checks). The compiler cannot see this: the
//! emulator is a public module of the same crate, so this test does.

use std::path::{Path, PathBuf};

const PRODUCT: [&str; 9] = [
    "src/sensors",
    "src/run",
    "src/monitor",
    "src/record",
    "src/control",
    "src/console",
    "src/iri",
    "src/profile",
    "workbench/src",
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The file without its test modules: `#[cfg(test)] mod x;` / `use …;` lines dropped,
/// everything from any other `#[cfg(test)]` on cut.
fn product_part(text: &str) -> String {
    let mut out = String::new();
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        if line.trim_start().starts_with("#[cfg(test)]") {
            let rest = line.trim_start().trim_start_matches("#[cfg(test)]").trim();
            let next = if rest.is_empty() {
                lines.peek().map_or("", |l| l.trim())
            } else {
                rest
            };
            let one_line_item =
                (next.contains("mod ") || next.starts_with("use ")) && next.ends_with(';');
            if one_line_item {
                if rest.is_empty() {
                    lines.next();
                }
                continue;
            }
            break;
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// Whether `text` names the emulator: `crate::sim`, `roadscan::sim`, `roadscan_sim` or a
/// path `sim::…` (not `…_sim::`, not inside an identifier).
fn names_the_emulator(text: &str) -> Option<String> {
    for (i, _) in text.match_indices("sim") {
        let before = text[..i].chars().next_back();
        let after = &text[i + 3..];
        let ident = |c: char| c.is_alphanumeric() || c == '_';
        let boundary_before = before.is_none_or(|c| !ident(c));
        let path = after.starts_with("::");
        let qualified = text[..i].ends_with("crate::") || text[..i].ends_with("roadscan::");
        let crate_name = text[..i].ends_with("roadscan_") && !after.starts_with(|c: char| ident(c));
        if (boundary_before && path)
            || (qualified && !after.starts_with(|c: char| ident(c)))
            || crate_name
        {
            let line = text[..i].lines().count();
            let start = text[..i].rfind('\n').map_or(0, |n| n + 1);
            let end = text[i..].find('\n').map_or(text.len(), |n| i + n);
            return Some(format!("line {line}: {}", text[start..end].trim()));
        }
    }
    None
}

#[test]
fn no_product_file_names_the_emulator() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in PRODUCT {
        rust_files(&root.join(dir), &mut files);
    }
    assert!(files.len() > 50, "only {} files found", files.len());
    let mut hits = Vec::new();
    for f in &files {
        let name = f
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if name.contains("test") {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        if let Some(hit) = names_the_emulator(&product_part(&text)) {
            hits.push(format!(
                "{} {hit}",
                f.strip_prefix(root).unwrap_or(f).display()
            ));
        }
    }
    assert!(
        hits.is_empty(),
        "product files name the emulator:\n{}",
        hits.join("\n")
    );
}

#[test]
fn the_scan_finds_what_it_looks_for() {
    // The checker itself: it must fire on each spelling and spare test modules and names
    // that merely contain "sim".
    for bad in [
        "use crate::sim::World;",
        "let s = roadscan::sim::SimSettings::default();",
        "use sim::settings;",
        "extern crate roadscan_sim;",
    ] {
        assert!(names_the_emulator(&product_part(bad)).is_some(), "{bad}");
    }
    for fine in [
        "let simple = 1; fn similar() {} // the sim_state file",
        "use super::sim_state::SimState;",
        "fn f() {}\n#[cfg(test)]\nmod tests;\nfn g() {}",
        "fn f() {}\n#[cfg(test)]\nmod tests {\n    use crate::sim::World;\n}",
    ] {
        assert!(names_the_emulator(&product_part(fine)).is_none(), "{fine}");
    }
}
