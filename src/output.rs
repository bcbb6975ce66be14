//! Output files and stdout of both programs: one overwrite rule (create-only unless `--force`)
//! and a quiet end when the reader of a pipe goes away.
//!
//! Every file a verb writes on request (`--csv`, `--out`, `--truth`, `--parquet`, …) is opened
//! through [`create`]: an existing file is never replaced without `--force`, and the program
//! then exits with [`EXIT_OUTPUT`]. Runs (`.mcap`) are never overwritten at all, `--force` or not
//! (they are opened by the run writer with `create_new`).

use std::fs::{File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// Exit code when an output was not written: it exists already (see `--force`) or cannot be
/// created. The same number as `roadscan-workbench process`'s.
pub const EXIT_OUTPUT: u8 = 4;

#[derive(Debug, Error)]
pub enum OutputError {
    #[error("{} exists already (use --force to overwrite)", path.display())]
    Exists { path: PathBuf },
    #[error("{} exists already: a run is never overwritten (give another --out)", path.display())]
    RunExists { path: PathBuf },
    /// The OS reason is the source, said once by whoever prints the chain.
    #[error("cannot create {}", path.display())]
    Create {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    #[error("cannot write {}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
}

/// Refuses, before any work is done, when one of `paths` exists and `force` is not given.
pub fn ensure_free<'a>(
    paths: impl IntoIterator<Item = &'a Path>,
    force: bool,
) -> Result<(), OutputError> {
    if force {
        return Ok(());
    }
    match paths.into_iter().find(|p| p.exists()) {
        Some(p) => Err(OutputError::Exists { path: p.into() }),
        None => Ok(()),
    }
}

/// Refuses an existing run file: runs are never overwritten, `--force` or not.
pub fn ensure_new_run(path: &Path) -> Result<(), OutputError> {
    if path.exists() {
        Err(OutputError::RunExists { path: path.into() })
    } else {
        Ok(())
    }
}

/// Opens `path` for writing: create-only, or truncating an existing file with `force`.
pub fn create(path: &Path, force: bool) -> Result<File, OutputError> {
    let mut o = OpenOptions::new();
    o.write(true);
    if force {
        o.create(true).truncate(true);
    } else {
        o.create_new(true);
    }
    o.open(path).map_err(|source| {
        if source.kind() == io::ErrorKind::AlreadyExists {
            OutputError::Exists { path: path.into() }
        } else {
            OutputError::Create {
                path: path.into(),
                source,
            }
        }
    })
}

/// Writes `bytes` to a new file at `path` (see [`create`]).
pub fn write(path: &Path, bytes: &[u8], force: bool) -> Result<(), OutputError> {
    use io::Write as _;
    let mut f = create(path, force)?;
    f.write_all(bytes)
        .and_then(|()| f.sync_all())
        .map_err(|source| OutputError::Write {
            path: path.into(),
            source,
        })
}

/// Exit code for an error that reached `main`: [`EXIT_OUTPUT`] for an output not written,
/// else `failure`.
pub fn exit_code(err: &anyhow::Error, failure: u8) -> u8 {
    if err.chain().any(|c| c.is::<OutputError>()) {
        EXIT_OUTPUT
    } else {
        failure
    }
}

/// The error and its causes on one line, each said once: a cause whose text its context already
/// quotes (`cannot open x: No such file` over `No such file`) is left out.
pub fn error_text(err: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in err.chain() {
        let said = cause.to_string();
        if said.is_empty() || text.contains(&said) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&said);
    }
    text
}

/// Whether `err` is stdout's reader having gone away (`… | head`): the end a pipe expects,
/// not a failure to report.
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|c| {
        let io = c.downcast_ref::<io::Error>().map(io::Error::kind);
        let json = c
            .downcast_ref::<serde_json::Error>()
            .and_then(serde_json::Error::io_error_kind);
        io.or(json) == Some(io::ErrorKind::BrokenPipe)
    })
}

/// Restores the default action of SIGPIPE (end the process quietly), as a Unix filter has it.
///
/// Rust starts programs with SIGPIPE ignored, so `println!` into a closed pipe panics
/// ("failed printing to stdout: Broken pipe"). A verb that writes only to stdout, files and TCP
/// (std sends with `MSG_NOSIGNAL`, so a closed TCP peer is still an `EPIPE` error) calls this
/// first; one that writes to a Unix socket or a child's pipe (the recorder, its clients, the
/// console) must not, or a peer hanging up would kill it mid-run.
pub fn default_sigpipe() {
    // SAFETY: installing SIG_DFL for SIGPIPE has no preconditions; done before any thread.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("roadscan-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).ok();
        dir.join(name)
    }

    #[test]
    fn an_existing_file_is_kept_without_force_and_replaced_with_it() {
        let p = temp("keep.csv");
        std::fs::write(&p, "keep").unwrap();
        let err = write(&p, b"new", false).unwrap_err();
        assert!(matches!(err, OutputError::Exists { .. }), "{err}");
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "keep");
        assert!(ensure_free([p.as_path()], false).is_err());
        write(&p, b"new", true).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        let code = exit_code(&anyhow::Error::new(err).context("clearance"), 1);
        assert_eq!(code, EXIT_OUTPUT);
        std::fs::remove_file(&p).ok();
    }

    #[test]
    fn a_cause_already_quoted_is_not_said_again() {
        #[derive(Debug, thiserror::Error)]
        #[error("cannot open x.mcap: {0}")]
        struct Quoting(#[source] io::Error);
        let os = io::Error::from(io::ErrorKind::NotFound);
        let err = anyhow::Error::new(Quoting(os)).context("reading x.mcap");
        let text = error_text(&err);
        assert_eq!(text.matches("not found").count(), 1, "{text}");
        assert!(
            text.starts_with("reading x.mcap: cannot open x.mcap"),
            "{text}"
        );
    }

    #[test]
    fn the_os_reason_is_said_once() {
        let p = Path::new("/nonexistent-dir-roadscan/x.csv");
        let err = anyhow::Error::new(create(p, false).unwrap_err());
        let text = format!("{err:#}");
        assert_eq!(text.matches("No such file").count(), 1, "{text}");
        assert!(text.contains("/nonexistent-dir-roadscan/x.csv"), "{text}");
    }
}
