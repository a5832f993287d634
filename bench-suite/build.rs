//! Embeds the source tree's git state at build time, so that `version.json`
//! names the commit the binary was built from, whatever folder it runs in.
//!
//! Sets `PATHSEARCH_GIT_COMMIT` (full hash), `PATHSEARCH_GIT_DESCRIBE`
//! (`git describe --always --dirty`) and `PATHSEARCH_GIT_DIRTY` (`true` when
//! tracked files differ from the commit), each empty when the source is not a
//! git checkout or git is missing, and `PATHSEARCH_BUILD_PROFILE` (cargo's
//! profile: `release`, `debug`).

use std::path::Path;
use std::process::Command;

fn git(root: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(root)
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let root = Path::new(&manifest)
        .parent()
        .expect("bench-suite sits in the workspace")
        .to_path_buf();
    // rerun when the sources of any crate the binary holds change (the dirty
    // flag) or when git moves (a commit, a checkout, staging)
    for p in [
        "Cargo.toml",
        "Cargo.lock",
        "worldgen/src",
        "agent/src",
        "bench-suite/src",
        "bench-suite/Cargo.toml",
        "agent/Cargo.toml",
        "worldgen/Cargo.toml",
    ] {
        println!("cargo:rerun-if-changed={}", root.join(p).display());
    }
    let commit = git(&root, &["rev-parse", "HEAD"]);
    if commit.is_some() {
        for args in [
            &["rev-parse", "--git-path", "HEAD"][..],
            &["rev-parse", "--git-path", "index"],
            &["rev-parse", "--git-path", "packed-refs"],
            &["rev-parse", "--symbolic-full-name", "HEAD"],
        ] {
            if let Some(p) = git(&root, args) {
                // `--symbolic-full-name` gives a ref name: its file
                let p = if p.starts_with("refs/") {
                    git(&root, &["rev-parse", "--git-path", &p]).unwrap_or(p)
                } else {
                    p
                };
                let p = Path::new(&p);
                let p = if p.is_absolute() {
                    p.to_path_buf()
                } else {
                    root.join(p)
                };
                // a missing file would rerun this script (and rebuild) every time
                if p.exists() {
                    println!("cargo:rerun-if-changed={}", p.display());
                }
            }
        }
    }
    let dirty = commit.as_ref().and_then(|_| {
        git(&root, &["status", "--porcelain", "--untracked-files=no"]).map(|s| !s.is_empty())
    });
    let describe = commit
        .as_ref()
        .and_then(|_| git(&root, &["describe", "--always", "--dirty"]));
    println!(
        "cargo:rustc-env=PATHSEARCH_GIT_COMMIT={}",
        commit.unwrap_or_default()
    );
    println!(
        "cargo:rustc-env=PATHSEARCH_GIT_DESCRIBE={}",
        describe.unwrap_or_default()
    );
    println!(
        "cargo:rustc-env=PATHSEARCH_GIT_DIRTY={}",
        dirty.map(|d| d.to_string()).unwrap_or_default()
    );
    println!(
        "cargo:rustc-env=PATHSEARCH_BUILD_PROFILE={}",
        std::env::var("PROFILE").unwrap_or_default()
    );
}
