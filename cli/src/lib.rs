//! What the workspace's binaries (`worldgen`, `bench-suite`) share and no
//! library needs: files written atomically ([`write_atomic`]), the temporary
//! files of killed writers removed ([`remove_stale_temp_files`]), and a command-line
//! parser's rendered usage error turned into one message ([`usage_message`]),
//! and the command line parsed with clap's help, version and usage errors
//! handled as both binaries do ([`parse_args`]).
//!
//! The libraries write no files: they hand bytes to their caller, and the
//! binaries write them through this crate.

use std::io::Write;
use std::path::{Path, PathBuf};

/// A command-line parser's rendered error (clap's) as one message: every
/// non-empty line before its usage block, joined by spaces and without the
/// `error: ` prefix, so that the names of missing arguments are kept; `bad
/// arguments` when no line is left. Control characters are kept as they are:
/// print the message through the binary's one-line escaping
/// (`worldgen::fsutil::one_line`).
pub fn usage_message(rendered: &str) -> String {
    let mut parts = Vec::new();
    for line in rendered.lines() {
        let line = line.trim();
        if line.starts_with("Usage:") || line.starts_with("For more information") {
            break;
        }
        if !line.is_empty() {
            parts.push(line.trim_start_matches("error: "));
        }
    }
    if parts.is_empty() {
        "bad arguments".into()
    } else {
        parts.join(" ")
    }
}

/// Parses the command line into `C`, or says why not and with which exit
/// status to stop: `--help` and `--version` are printed through `say` (which
/// treats a closed pipe as a quiet success) with status 0; a usage error is
/// printed on stderr as one line, `PROGRAM: MESSAGE (see PROGRAM --help)`
/// ([`usage_message`], control characters escaped by `one_line`), with
/// status 2.
pub fn parse_args<C: clap::Parser>(
    program: &str,
    say: &dyn Fn(&str),
    one_line: &dyn Fn(&str) -> String,
) -> Result<C, std::process::ExitCode> {
    match C::try_parse() {
        Ok(c) => Ok(c),
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                // help on a closed pipe is still a success
                let mut text = e.render().to_string();
                if !text.ends_with('\n') {
                    text.push('\n');
                }
                say(&text);
                return Err(std::process::ExitCode::SUCCESS);
            }
            eprintln!(
                "{program}: {} (see {program} --help)",
                one_line(&usage_message(&e.render().to_string()))
            );
            Err(std::process::ExitCode::from(2))
        }
    }
}

/// The temporary file [`write_atomic`] writes `path` through: `.NAME.tmp.PID`
/// in the same folder.
fn temp_path(path: &Path) -> std::io::Result<PathBuf> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} is not a file name", path.display()),
        )
    })?;
    Ok(dir.join(format!(
        ".{}.tmp.{}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

/// Writes `bytes` to `path` through a temporary file in the same folder
/// (`.NAME.tmp.PID`), flushed to disk, then renamed over `path`. On error the
/// temporary file is removed and `path` is untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temp_path(path)?;
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Removes the temporary files of [`write_atomic`] (`.NAME.tmp.PID`) that
/// killed processes left in the folders `dirs`: those of processes that no
/// longer run (checked in `/proc`; where there is no `/proc`, nothing is
/// removed). The files of this process are left alone, and so are folders that
/// cannot be read. Returns how many files were removed.
pub fn remove_stale_temp_files(dirs: &[&Path]) -> usize {
    let proc_fs = Path::new("/proc/self").exists();
    if !proc_fs {
        return 0;
    }
    let mut n = 0;
    for d in dirs {
        let Ok(entries) = std::fs::read_dir(d) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let Some(pid) = name
                .strip_prefix('.')
                .and_then(|r| r.rsplit_once(".tmp."))
                .and_then(|(_, pid)| pid.parse::<u32>().ok())
            else {
                continue;
            };
            let alive = pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists();
            if !alive && std::fs::remove_file(e.path()).is_ok() {
                n += 1;
            }
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh empty folder under the system's temporary folder.
    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("pathsearch-cli-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn usage_message_keeps_every_line_before_the_usage_block() {
        fn check(rendered: &str, expected: &str) {
            assert_eq!(usage_message(rendered), expected, "{rendered:?}");
        }
        check(
            "error: the following required arguments were not provided:\n  --out <DIR>\n\nUsage: x --out <DIR>\n\nFor more information, try '--help'.\n",
            "the following required arguments were not provided: --out <DIR>",
        );
        check(
            "error: unexpected argument '--x' found\n\nFor more information, try '--help'.\n",
            "unexpected argument '--x' found",
        );
        check("Usage: x\n", "bad arguments");
        check("", "bad arguments");
    }

    #[test]
    fn write_atomic_replaces_the_file_and_leaves_no_temporary() {
        let d = scratch("atomic");
        let f = d.join("a.txt");
        write_atomic(&f, b"one").unwrap();
        write_atomic(&f, b"two").unwrap();
        assert_eq!(std::fs::read(&f).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn write_atomic_into_a_missing_folder_fails_and_writes_nothing() {
        let d = scratch("missing");
        assert!(write_atomic(&d.join("missing/b.txt"), b"x").is_err());
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn write_atomic_refuses_a_path_without_a_file_name() {
        let e = write_atomic(Path::new("/"), b"x").unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput, "{e}");
    }

    /// Killed runs left `.NAME.tmp.PID` files that later runs never removed.
    #[test]
    fn stale_temp_files_of_dead_processes_are_removed() {
        if !Path::new("/proc/self").exists() {
            return; // no way to tell a dead process here; nothing is removed
        }
        let d = scratch("stale");
        std::fs::create_dir_all(d.join("seeds")).unwrap();
        // a PID above the kernel's maximum (2^22) never runs
        let dead = d.join("seeds/.3.json.tmp.99999999");
        let mine = d.join(format!(".summary.json.tmp.{}", std::process::id()));
        let other = d.join("seeds/3.json");
        for f in [&dead, &mine, &other] {
            std::fs::write(f, "x").unwrap();
        }
        assert_eq!(remove_stale_temp_files(&[&d, &d.join("seeds")]), 1);
        assert!(!dead.exists() && mine.exists() && other.exists());
        // a folder that does not exist is skipped
        assert_eq!(remove_stale_temp_files(&[&d.join("missing")]), 0);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
