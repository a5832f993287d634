//! Writing files: atomic writes of bytes, JSON and CSV, standard output that
//! never panics ([`say`]), and the build's version information.

use anyhow::{Context, Result};
use pathsearch_cli::write_atomic;
use serde::Serialize;
use std::path::Path;

/// Writes `text` to standard output (what `out!` and `outln!` expand to). A
/// closed pipe (`bench-suite list | head -1`) is a quiet success: the reader
/// has what it wanted, and the rest of the output is dropped. Any other write
/// error is reported once on stderr.
pub fn say(text: &str) {
    use std::io::Write;
    use std::sync::atomic::{AtomicBool, Ordering};
    static FAILED: AtomicBool = AtomicBool::new(false);
    if FAILED.load(Ordering::Relaxed) {
        return;
    }
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        FAILED.store(true, Ordering::Relaxed);
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("bench-suite: cannot write to standard output: {e}");
        }
    }
}

/// Removes the temporary files of interrupted atomic writes that killed runs
/// left in the run folder `dir` and its `seeds/`
/// ([`pathsearch_cli::remove_stale_temp_files`]). Returns how many were removed.
pub fn remove_stale_temp_files(dir: &Path) -> usize {
    pathsearch_cli::remove_stale_temp_files(&[dir, &dir.join("seeds")])
}

/// Writes pretty JSON atomically.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).context("serialising")? + "\n";
    write_file(path, text.as_bytes())
}

/// Writes bytes atomically.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

/// The build that produced a result, as embedded at build time (`build.rs`),
/// so that it is the same from whatever folder the binary runs in.
#[derive(Serialize)]
pub struct VersionInfo {
    /// bench-suite's crate version.
    pub version: &'static str,
    /// `git describe --always --dirty` of the source tree the binary was built
    /// from; null when it was not a git checkout.
    pub git: Option<&'static str>,
    /// The full commit hash the binary was built from; null outside git.
    pub commit: Option<&'static str>,
    /// True when tracked files differed from that commit at build time (the
    /// binary holds uncommitted changes); null outside git.
    pub dirty: Option<bool>,
    /// cargo's profile of the build (`release`, `debug`).
    pub profile: &'static str,
    /// True when built with debug assertions (the `dev` and `test` profiles).
    pub debug_assertions: bool,
    /// Target architecture and operating system, e.g. `x86_64-linux`.
    pub target: String,
    /// The kernel path the networks ran on (`avx512`, `avx2-fma` or `portable`;
    /// chosen at run time, see `agent::kernels`). Results do not depend on it.
    pub kernels: &'static str,
    /// When the folder was made (UTC).
    pub created: String,
}

/// A build-time value of `build.rs`, `None` when empty.
fn embedded(v: &'static str) -> Option<&'static str> {
    (!v.is_empty()).then_some(v)
}

/// Version information of this build.
pub fn version_info() -> VersionInfo {
    VersionInfo {
        version: env!("CARGO_PKG_VERSION"),
        git: embedded(env!("PATHSEARCH_GIT_DESCRIBE")),
        commit: embedded(env!("PATHSEARCH_GIT_COMMIT")),
        dirty: embedded(env!("PATHSEARCH_GIT_DIRTY")).map(|d| d == "true"),
        profile: env!("PATHSEARCH_BUILD_PROFILE"),
        debug_assertions: cfg!(debug_assertions),
        target: format!("{}-{}", std::env::consts::ARCH, std::env::consts::OS),
        kernels: agent::kernels::active_path().name(),
        created: utc_stamp(),
    }
}

/// The current UTC time as `YYYY-MM-DDTHH-MM-SSZ` (safe in file names).
pub fn utc_stamp() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // civil-from-days (Howard Hinnant)
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}-{:02}-{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// `rows` as CSV bytes, a header line first.
pub fn to_csv<T: Serialize>(rows: &[T]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Killed runs left `.NAME.tmp.PID` files that later runs never removed.
    #[test]
    fn stale_temp_files_of_dead_processes_are_removed() {
        if !Path::new("/proc/self").exists() {
            return; // no way to tell a dead process here; nothing is removed
        }
        let d = std::env::temp_dir().join(format!("bench-stale-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("seeds")).unwrap();
        // a PID above the kernel's maximum (2^22) never runs
        let dead = d.join("seeds/.3.json.tmp.99999999");
        let mine = d.join(format!(".summary.json.tmp.{}", std::process::id()));
        let other = d.join("seeds/3.json");
        for f in [&dead, &mine, &other] {
            std::fs::write(f, "x").unwrap();
        }
        assert_eq!(remove_stale_temp_files(&d), 1);
        assert!(!dead.exists() && mine.exists() && other.exists());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn utc_stamp_has_the_documented_shape() {
        let s = utc_stamp();
        assert_eq!(s.len(), 20, "{s}");
        assert!(
            s.starts_with("20") && s.ends_with('Z') && !s.contains(':'),
            "{s}"
        );
    }
}
