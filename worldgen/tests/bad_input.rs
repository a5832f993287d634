//! The bad-input matrix of the `worldgen` binary: every case gives
//! its exit code (2 usage error, 1 runtime failure), exactly one line on stderr
//! naming the problem, nothing on stdout, and writes nothing (its working
//! folder is unchanged).

use serde_json::{json, Value};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const USAGE: i32 = 2;
const RUNTIME: i32 = 1;

/// A fresh empty working folder for one case.
fn work_dir(tag: usize) -> PathBuf {
    let d = std::env::temp_dir().join(format!("worldgen-bad-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every entry under `dir`, hidden ones included, with its size.
fn listing(dir: &Path) -> Vec<(PathBuf, u64)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let meta = e.metadata().unwrap();
            if meta.is_dir() {
                stack.push(e.path());
            }
            out.push((e.path(), meta.len()));
        }
    }
    out.sort();
    out
}

/// Runs `worldgen args` in a fresh folder holding `files`, with `stdin` on
/// standard input, and asserts the exit code, one stderr line containing
/// `needle`, empty stdout, and an unchanged folder.
fn check(args: &[&str], stdin: Option<&[u8]>, code: i32, needle: &str) {
    check_with(args, &[], stdin, code, needle)
}

fn check_with(
    args: &[&str],
    files: &[(&str, &[u8])],
    stdin: Option<&[u8]>,
    code: i32,
    needle: &str,
) {
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let dir = work_dir(N.fetch_add(1, std::sync::atomic::Ordering::Relaxed));
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let before = listing(&dir);
    let mut child = Command::new(env!("CARGO_BIN_EXE_worldgen"))
        .args(args)
        .current_dir(&dir)
        .stdin(if stdin.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    if let Some(bytes) = stdin {
        // the binary may stop reading early; a closed pipe here is fine
        let _ = child.stdin.take().unwrap().write_all(bytes);
    }
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(
        o.status.code(),
        Some(code),
        "{args:?}: exit code; stderr {err:?}"
    );
    assert!(
        o.stdout.is_empty(),
        "{args:?} wrote {} bytes to stdout",
        o.stdout.len()
    );
    assert_eq!(
        err.lines().count(),
        1,
        "{args:?}: not one stderr line: {err:?}"
    );
    assert!(err.starts_with("worldgen: "), "{args:?}: {err:?}");
    assert!(
        err.contains(needle),
        "{args:?}: {err:?} does not name {needle:?}"
    );
    assert_eq!(listing(&dir), before, "{args:?} changed its folder");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn png_of(w: u32, h: u32, f: impl Fn(u32, u32) -> u8) -> Vec<u8> {
    let img = image::GrayImage::from_fn(w, h, |x, y| image::Luma([f(x, y)]));
    let mut c = std::io::Cursor::new(Vec::new());
    img.write_to(&mut c, image::ImageFormat::Png).unwrap();
    c.into_inner()
}

/// The `standard` set as JSON, changed by `edit`.
fn standard_with(edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    let mut v: Value = serde_json::from_str(&worldgen::TestSet::standard().to_json()).unwrap();
    edit(&mut v);
    serde_json::to_vec(&v).unwrap()
}

/// The `standard` set with its one world's spec changed by `edit`.
fn spec_with(edit: impl FnOnce(&mut serde_json::Map<String, Value>)) -> Vec<u8> {
    standard_with(|v| edit(v["worlds"][0]["source"]["spec"].as_object_mut().unwrap()))
}

#[test]
fn usage_errors_exit_2_with_one_line_naming_the_problem() {
    let cases: &[(&[&str], &str)] = &[
        (&[], "no --kind"),
        (&["--kind", "spiral"], "unknown kind 'spiral'"),
        (
            &["--kind", "static", "--seed", "-1"],
            "must be a whole number >= 0",
        ),
        (&["--kind", "static", "--seed", "abc"], "invalid digit"),
        (
            &["--kind", "static", "--seed", "18446744073709551616"],
            "too large",
        ),
        (&["--kind", "static", "--size", "50x50"], "70x70"),
        (&["--kind", "one-corner", "--size", "0x0"], "out of range"),
        (&["--kind", "one-corner", "--size", "5x5"], "17..=4096"),
        (
            &["--kind", "one-corner", "--size", "100000x100000"],
            "out of range",
        ),
        (
            &["--kind", "one-corner", "--size", "axb"],
            "cannot read size 'axb'",
        ),
        (
            &["--kind", "multi-corner", "--corners", "6..2"],
            "MIN is larger than MAX",
        ),
        (
            &["--kind", "multi-corner", "--corners", "100001"],
            "at most 1168",
        ),
        (
            &["--kind", "multi-corner", "--corners", "19..19"],
            "at most 18 corners fit",
        ),
        (
            &["--kind", "multi-corner", "--corners", "0..3"],
            "at least 1 corner",
        ),
        (&["--kind", "static", "--corners", "2..3"], "does not apply"),
        (&["--kind", "one-corner", "--any-angle"], "does not apply"),
        (&["--kind", "static", "--target", "circle"], "plus or line"),
        (
            &["--kind", "static", "--generator", "theirs"],
            "ours or code",
        ),
        (
            &[
                "--kind",
                "multi-corner",
                "--generator",
                "code",
                "--corners",
                "2..3",
            ],
            "--corners",
        ),
        (
            &["--kind", "static", "--scale", "0"],
            "at least 1 and at most 32",
        ),
        (
            &["--kind", "static", "--scale", "-2"],
            "at least 1 and at most 32",
        ),
        (
            &["--kind", "static", "--format", "bmp"],
            "invalid value 'bmp'",
        ),
        (&["--bogus"], "--bogus"),
        (&["testset"], "<NAME>"),
        (&["testset", "nonsense"], "unknown test set 'nonsense'"),
        (&["testset", "multi-corner", "--worlds", "0"], "at least 1"),
        (&["testset", "multi-corner", "--worlds", "-5"], "at least 1"),
        (
            &["testset", "multi-corner", "--worlds", "10001"],
            "at most 10000",
        ),
        (&["testset", "multi-corner", "--starts", "0"], "at least 1"),
        (
            &["testset", "multi-corner", "--first", "9223372036854775808"],
            "at most 2^63",
        ),
        (
            &[
                "testset",
                "multi-corner",
                "--first",
                "9223372036854775807",
                "--worlds",
                "2",
            ],
            "at most 2^63",
        ),
        (
            &["testset", "multi-corner", "--first", "-1"],
            "whole number >= 0",
        ),
        (&["testset", "--any-start", "standard"], "--from-dir"),
        (&["datasets"], "--check <DIR>"),
        (
            &["datasets", "--check", "no-such-folder"],
            "is not a folder",
        ),
        (&["check"], "<FILE>"),
        (&["check", "-", "--size", "7y"], "cannot read size '7y'"),
    ];
    for (args, needle) in cases {
        check(args, None, USAGE, needle);
    }
}

#[test]
fn bad_files_exit_1_with_one_line_naming_the_problem() {
    let good = |x: u32, y: u32| match (x, y) {
        (30, 20) => 255,
        (10..=40, 20) => 150,
        _ => 0,
    };
    let png = png_of(70, 70, good);
    check(
        &["check", "missing.png"],
        None,
        RUNTIME,
        "cannot read missing.png",
    );
    check(
        &["check", "/dev/zero"],
        None,
        RUNTIME,
        "larger than 67108864 bytes",
    );
    check(&["check", "."], None, RUNTIME, "it is a folder");
    check(
        &["check", "-"],
        Some(b"hello"),
        RUNTIME,
        "not a readable PNG",
    );
    check(
        &["check", "-"],
        Some(&png[..png.len() / 2]),
        RUNTIME,
        "not a readable PNG",
    );
    check(
        &["check", "-"],
        Some(&png_of(60, 70, good)),
        RUNTIME,
        "wrong size",
    );
    check(
        &["check", "-"],
        Some(&png_of(70, 70, |x, y| good(x, y).min(150))),
        RUNTIME,
        "no target",
    );
    check(
        &["check", "-", "--size", "5000x8"],
        Some(&png_of(5000, 8, |_, _| 0)),
        RUNTIME,
        "out of range",
    );
    let set_cases: Vec<(Vec<u8>, &str)> = vec![
        (standard_with(|v| v["starts"] = json!([])), "has no start"),
        (standard_with(|v| v["worlds"] = json!([])), "has no world"),
        (
            standard_with(|v| {
                v["starts"][0]["x"] = json!(15);
                v["starts"][0]["y"] = json!(37);
            }),
            "it is on the target",
        ),
        (
            standard_with(|v| {
                v["starts"][0]["x"] = json!(15);
                v["starts"][0]["y"] = json!(39);
            }),
            "its view holds a target pixel",
        ),
        (
            standard_with(|v| {
                v["starts"][0]["x"] = json!(60);
                v["starts"][0]["y"] = json!(60);
            }),
            "its view shows no path pixel",
        ),
        (
            standard_with(|v| v["starts"][0]["x"] = json!(70)),
            "is outside its 70x70 world",
        ),
        (
            standard_with(|v| v["starts"][0]["y"] = json!(-1)),
            "is outside its 70x70 world",
        ),
        (
            standard_with(|v| v["starts"][0]["world"] = json!(5)),
            "names world 5",
        ),
        (
            standard_with(|v| {
                let d = v["starts"][0]["distance"].as_u64().unwrap();
                v["starts"][0]["distance"] = json!(d + 1);
            }),
            "records distance",
        ),
        (
            standard_with(|v| v["starts"][0]["corners"] = json!(7)),
            "records corners 7",
        ),
        (
            standard_with(|v| v["view"] = json!(4)),
            "view 4 must be odd",
        ),
        (
            standard_with(|v| v["view"] = json!(100001)),
            "view 100001 must be odd",
        ),
        (
            standard_with(|v| v["worlds"][0]["sha256"] = json!("xyz")),
            "not 64 lowercase hex",
        ),
        (
            standard_with(|v| v["worlds"][0]["sha256"] = json!("0".repeat(64))),
            "does not match its sha256",
        ),
        (
            standard_with(|v| v["colour"] = json!("red")),
            "unknown field `colour`",
        ),
        (
            standard_with(|v| v["worlds"][0]["source"] = json!({"file": "gone.png"})),
            "cannot read",
        ),
        (
            spec_with(|s| {
                s.insert("kind".into(), json!("one-corner"));
                s.insert("width".into(), json!(0));
            }),
            "size 0x70 is out of range for one-corner",
        ),
        (
            spec_with(|s| {
                s.insert("kind".into(), json!("one-corner"));
                s.insert("width".into(), json!(5));
                s.insert("height".into(), json!(5));
            }),
            "17..=4096",
        ),
        (
            spec_with(|s| {
                s.insert("kind".into(), json!("one-corner"));
                s.insert("width".into(), json!(100000));
                s.insert("height".into(), json!(100000));
            }),
            "out of range",
        ),
        (
            spec_with(|s| {
                s.insert("kind".into(), json!("multi-corner"));
                s.insert("corners".into(), json!({"min": 100001, "max": 100001}));
            }),
            "at most 1168",
        ),
        (b"{ not json".to_vec(), "not a test set"),
    ];
    for (bytes, needle) in &set_cases {
        check(&["check", "-"], Some(bytes), RUNTIME, needle);
    }
    // the same set from a file in the folder
    check_with(
        &["check", "set.json"],
        &[("set.json", &set_cases[0].0)],
        None,
        RUNTIME,
        "has no start",
    );
    check(
        &["testset", "--from-dir", "no-such-folder"],
        None,
        RUNTIME,
        "cannot read folder",
    );
    check(
        &["--kind", "static", "-o", "no-dir/x.png"],
        None,
        RUNTIME,
        "cannot write no-dir/x.png",
    );
    check(
        &["testset", "standard", "-o", "no-dir/s.json"],
        None,
        RUNTIME,
        "cannot write no-dir/s.json",
    );
}

#[test]
fn a_closed_output_pipe_ends_quietly_with_status_0() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_worldgen"))
        .args(["testset", "standard"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut head = [0u8; 100];
    child
        .stdout
        .as_mut()
        .unwrap()
        .read_exact(&mut head)
        .unwrap();
    drop(child.stdout.take()); // like `| head -c 100`
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn every_help_documents_the_exit_codes() {
    for args in [
        &["--help"][..],
        &["testset", "--help"],
        &["check", "--help"],
        &["datasets", "--help"],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_worldgen"))
            .args(args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0));
        let h = String::from_utf8(o.stdout).unwrap();
        assert!(
            h.contains("Exit status: 0") && h.contains("1 ") && h.contains("2 usage error"),
            "{args:?}: {h}"
        );
    }
}

#[test]
fn check_reads_a_valid_world_and_set_from_standard_input() {
    for bytes in [
        worldgen::WorldSpec::static_world().generate().to_png(),
        worldgen::TestSet::standard().to_json().into_bytes(),
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_worldgen"))
            .args(["check", "-"])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        child.stdin.take().unwrap().write_all(&bytes).unwrap();
        let o = child.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).starts_with("standard input: ok"));
    }
}
