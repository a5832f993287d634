//! Bad input to the real `bench-suite` binary: each case exits with its code
//! (2 usage error, 1 runtime failure), prints one line on stderr naming the
//! problem, nothing on stdout, and writes nothing.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// A fresh folder holding the fixture files the cases name.
fn fixture(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bench-bad-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let files: [(&str, &[u8]); 6] = [
        ("bad.json", br#"{"episodes": "many"}"#),
        ("notjson.json", b"not json"),
        ("bad.png", b"\x89PNG garbage"),
        (
            "empty-set.json",
            br#"{"name":"x","description":"","view":7,"worlds":[],"starts":[]}"#,
        ),
        ("wrongfield.json", br#"{"episodes": 5, "no_such_field": 1}"#),
        ("even-seen-map.json", br#"{"seen_map": {"size": 8}}"#),
    ];
    for (name, bytes) in files {
        std::fs::write(d.join(name), bytes).unwrap();
    }
    d
}

/// Every file under `d`, sorted.
fn listing(d: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![d.to_path_buf()];
    while let Some(p) = stack.pop() {
        for e in std::fs::read_dir(&p).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p.clone());
            }
            out.push(p);
        }
    }
    out.sort();
    out
}

/// Runs `args` in `dir`; asserts the exit `code`, one stderr line containing
/// `needle`, empty stdout, and no file created.
fn check(dir: &Path, args: &[&str], code: i32, needle: &str) {
    let before = listing(dir);
    let o = Command::new(env!("CARGO_BIN_EXE_bench-suite"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err}");
    assert!(err.starts_with("bench-suite: "), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
    assert!(o.stdout.is_empty(), "{args:?} printed on stdout");
    assert_eq!(listing(dir), before, "{args:?} wrote files");
}

const USAGE: i32 = 2;
const RUNTIME: i32 = 1;

#[test]
fn bad_arguments_are_usage_errors() {
    let d = fixture("usage");
    for (args, needle) in [
        (&["nosuchcmd"][..], "unrecognized subcommand 'nosuchcmd'"),
        (
            &["run", "--nosuchflag"],
            "unexpected argument '--nosuchflag'",
        ),
        (&["run", "--seeds", "5..5"], "is empty"),
        (&["run", "--seeds", "a"], "expected A..B"),
        (&["run", "--seeds", "-1"], "'-1' for '--seeds"),
        (
            &["run", "--seeds", "2147483648"],
            "largest run seed 2147483647",
        ),
        (&["run", "--seeds", "0..200000"], "more than 100000 seeds"),
        (&["run", "--episodes", "-5"], "not negative"),
        (&["run", "--episodes", "0"], "must be at least 1"),
        (&["run", "--episodes", "x"], "not a whole number"),
        (&["run", "--threads", "0"], "1..=1024"),
        (&["run", "--threads", "2000"], "1..=1024"),
        (&["run", "--shard", "3/2"], "0 <= I < N"),
        (&["run", "--shard", "x"], "expected I/N"),
        (&["run", "--kernels", "sse9"], "unknown path"),
        (&["run", "--agent", "nosuch"], "unknown preset 'nosuch'"),
        (&["run", "--world", "nosuch"], "unknown --world 'nosuch'"),
        (
            &["run", "--world", "one-corner-any-angle"],
            "only rotated takes -any-angle",
        ),
        (
            &["run", "--world", "one-corner", "--train-worlds", "0"],
            "1..=100000",
        ),
        (
            &["run", "--world", "one-corner", "--train-worlds", "many"],
            "must be 'fresh'",
        ),
        (
            &["run", "--world", "one-corner", "--train-worlds", "100001"],
            "1..=100000",
        ),
        (&["experiment"], "<NAME>"),
        (&["experiment", "nosuch"], "unknown experiment 'nosuch'"),
        (
            &["experiment", "table1", "--base", "nosuch"],
            "use code or text",
        ),
        (
            &["experiment", "ablation", "--base", "text"],
            "holds both bases",
        ),
        (
            &["experiment", "table1", "--kind", "one-corner"],
            "belong to the generalization",
        ),
        (&["experiment", "generalization"], "needs --kind"),
        (
            &["experiment", "generalization", "--kind", "static"],
            "not a kind with random worlds",
        ),
        (
            &[
                "experiment",
                "generalization",
                "--kind",
                "one-corner",
                "--any-angle",
            ],
            "--any-angle applies to --kind rotated only",
        ),
        (
            &[
                "experiment",
                "generalization",
                "--kind",
                "one-corner",
                "--variants",
                "nosuch",
            ],
            "--variants: unknown preset",
        ),
        (
            &[
                "experiment",
                "generalization",
                "--kind",
                "one-corner",
                "--variants",
                "oracle",
            ],
            "reference policies are always scored",
        ),
        (
            &[
                "experiment",
                "generalization",
                "--kind",
                "one-corner",
                "--base",
                "text",
            ],
            "--base belongs to the table experiments",
        ),
        (&["show", "nosuch"], "unknown preset 'nosuch'"),
        (&["show", "best", "--base", "x"], "use code or text"),
        (&["compare"], "<DIR>"),
        (&["compare", "--reps", "0", "a"], "must be at least 1"),
        (&["compare", "--reps", "-3", "a"], "not negative"),
        (&["compare", "--seed", "-3", "a"], "not negative"),
        (&["merge"], "--out <DIR> <DIR>..."),
        (&["redraw"], "<DIR>"),
        (&["pack"], "<DIR>"),
    ] {
        check(&d, args, USAGE, needle);
    }
    // a file named like a preset, in the current folder
    let d = fixture("shadow");
    std::fs::write(d.join("best"), br#"{"episodes": 3}"#).unwrap();
    check(
        &d,
        &["run", "--agent", "best"],
        USAGE,
        "both a preset name and a file",
    );
}

#[test]
fn unreadable_or_invalid_files_are_runtime_failures() {
    let d = fixture("runtime");
    for (args, needle) in [
        (
            &["run", "--agent", "missing.json"][..],
            "cannot read missing.json",
        ),
        (&["run", "--agent", "bad.json"], "agent config bad.json"),
        (
            &["run", "--agent", "notjson.json"],
            "agent config notjson.json",
        ),
        (&["run", "--agent", "wrongfield.json"], "no_such_field"),
        (
            &["run", "--agent", "even-seen-map.json"],
            "seen_map.size 8 must be odd, at least env.view (7) and at most 127",
        ),
        (
            &["run", "--agent", "/dev/zero"],
            "larger than 16777216 bytes",
        ),
        (&["run", "--world", "bad.png"], "not a readable PNG"),
        (&["run", "--world", "missing.png"], "missing.png"),
        (&["run", "--testset", "empty-set.json"], "empty-set.json"),
        (
            &["run", "--testset", "missing.json"],
            "cannot read missing.json",
        ),
        (
            &["run", "--testset", "/dev/zero"],
            "larger than 67108864 bytes",
        ),
        (&["run", "--testset", "bad.json"], "not a test set"),
        (
            &["merge", "nosuch", "--out", "o"],
            "is nosuch a bench-suite run folder",
        ),
        (
            &["compare", "nosuch"],
            "nosuch is not a bench-suite run folder",
        ),
        (&["compare", ".", "."], "given twice"),
        (&["redraw", "nosuch"], "nosuch"),
        (&["pack", "nosuch"], "nosuch is not a folder"),
        (&["unpack", "nosuch"], "nosuch is not a folder"),
    ] {
        check(&d, args, RUNTIME, needle);
    }
}

/// A `--testset` file named like a built-in set of the run (as `worldgen
/// testset multi-corner --first N` names its validation worlds) used to take
/// that set's place in every table, under its name: it is refused.
#[test]
fn a_testset_named_like_a_built_in_set_is_refused() {
    let d = fixture("same-name");
    let set = worldgen::TestSet::standard();
    std::fs::write(
        d.join("standard-again.json"),
        serde_json::to_vec(&set).unwrap(),
    )
    .unwrap();
    check(
        &d,
        &[
            "run",
            "--agent",
            "follow",
            "--testset",
            "standard-again.json",
        ],
        RUNTIME,
        "its name \"standard\" is taken by another set of this run",
    );
    // renamed, the same set is scored beside the built-in one
    let renamed = worldgen::TestSet {
        name: "standard-again".into(),
        ..set
    };
    std::fs::write(
        d.join("renamed.json"),
        serde_json::to_vec(&renamed).unwrap(),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_bench-suite"))
        .args(["run", "--agent", "follow", "--seeds", "0..1", "--testset"])
        .args(["renamed.json", "--out", "out"])
        .current_dir(&d)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        out.contains("| standard |") && out.contains("| standard-again |"),
        "{out}"
    );
}

/// `bench-suite list | head -1` used to end with a "Broken pipe" panic: a
/// closed standard output is a quiet success.
#[test]
fn a_closed_pipe_is_a_quiet_success() {
    for args in [&["list"][..], &["show", "best"], &["--help"]] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_bench-suite"))
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader goes away before reading
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
}

/// Every `--help` states the exit codes.
#[test]
fn every_help_documents_the_exit_codes() {
    for cmd in [
        "",
        "run",
        "merge",
        "experiment",
        "list",
        "show",
        "compare",
        "pack",
        "unpack",
        "redraw",
    ] {
        let mut args = vec![cmd, "--help"];
        args.retain(|a| !a.is_empty());
        let o = Command::new(env!("CARGO_BIN_EXE_bench-suite"))
            .args(&args)
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{args:?}");
        assert!(
            out.contains("Exit status: 0 success; 1 runtime failure"),
            "{args:?}: {out}"
        );
        assert!(out.contains("2 usage error"), "{args:?}");
    }
}
