//! The real `worldgen` binary, run as a user would, good and bad inputs alike.

use std::io::Write;
use std::process::{Command, Output, Stdio};

fn worldgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_worldgen"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Bad input: non-zero exit, nothing on stdout, one line on stderr containing `needle`.
fn check_refused(args: &[&str], needle: &str) {
    let o = worldgen(args);
    assert!(!o.status.success(), "{args:?} succeeded");
    assert!(o.stdout.is_empty(), "{args:?} wrote to stdout");
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{args:?}: not one line: {e}");
    assert!(
        e.contains(needle),
        "{args:?}: {e:?} does not mention {needle:?}"
    );
}

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("worldgen-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn readme_example_writes_the_seeded_png_to_stdout() {
    let o = worldgen(&["--kind", "multi-corner", "--seed", "7"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let spec = worldgen::WorldSpec::new(
        worldgen::Kind::MultiCorner,
        7,
        &worldgen::WorldParams::default(),
    )
    .unwrap();
    assert_eq!(o.stdout, spec.generate().to_png());
    assert_eq!(&o.stdout[1..4], b"PNG");
}

/// bench-suite and the test sets call the any-angle rotation
/// `rotated-any-angle`; worldgen used to refuse that name.
#[test]
fn rotated_any_angle_is_rotated_with_any_angle() {
    let a = worldgen(&["--kind", "rotated-any-angle", "--seed", "3"]);
    let b = worldgen(&["--kind", "rotated", "--any-angle", "--seed", "3"]);
    assert!(a.status.success(), "{}", stderr(&a));
    assert!(b.status.success(), "{}", stderr(&b));
    assert_eq!(a.stdout, b.stdout);
    let plain = worldgen(&["--kind", "rotated", "--seed", "3"]);
    assert_ne!(a.stdout, plain.stdout);
}

#[test]
fn ascii_and_json_formats() {
    let o = worldgen(&["--kind", "static", "--format", "ascii"]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert_eq!(text.lines().count(), 70);
    assert_eq!(text.matches('T').count(), 5);
    let o = worldgen(&["--kind", "static", "--format", "ascii", "--target", "line"]);
    let line = String::from_utf8(o.stdout).unwrap();
    assert_eq!(line.matches('T').count(), 3);
    assert_eq!(line.lines().nth(37).unwrap().find('T'), Some(15));
    check_refused(
        &["--kind", "static", "--target", "ring"],
        "cannot read target shape 'ring'",
    );
    let o = worldgen(&["--kind", "one-corner", "--seed", "3", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["spec"]["kind"], "one-corner");
    assert_eq!(v["corners"].as_array().unwrap().len(), 1);
    assert_eq!(v["rows"].as_array().unwrap().len(), 70);
}

#[test]
fn output_file_is_written_and_checks_ok() {
    let d = temp_dir("out");
    let f = d.join("w.png");
    let o = worldgen(&[
        "--kind",
        "multi-corner",
        "--seed",
        "3",
        "--size",
        "90x50",
        "--corners",
        "3..5",
        "-o",
        f.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.is_empty());
    let o = worldgen(&["check", f.to_str().unwrap(), "--size", "90x50"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("ok: 90x50"), "{out}");
    // no temporary file is left behind
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
}

#[test]
fn bad_generation_inputs_are_refused_with_one_line() {
    check_refused(&["--kind", "spiral"], "unknown kind 'spiral'");
    check_refused(&["--kind", "static", "--seed", "-3"], "-3");
    check_refused(&["--kind", "static", "--seed", "abc"], "invalid digit");
    check_refused(
        &["--kind", "multi-corner", "--corners", "40..40"],
        "at most 18 corners",
    );
    check_refused(
        &["--kind", "multi-corner", "--corners", "6..2"],
        "MIN is larger than MAX",
    );
    check_refused(
        &["--kind", "multi-corner", "--corners", "two"],
        "corner range",
    );
    check_refused(&["--kind", "static", "--size", "50x50"], "70x70");
    check_refused(&["--kind", "one-corner", "--size", "10x10"], "out of range");
    check_refused(&["--kind", "static", "--corners", "2..3"], "does not apply");
    check_refused(&["--kind", "one-corner", "--any-angle"], "does not apply");
    check_refused(&["--seed", "1"], "no --kind");
    check_refused(&["--bogus"], "--bogus");
}

fn write(d: &std::path::Path, name: &str, bytes: &[u8]) -> String {
    let p = d.join(name);
    std::fs::File::create(&p).unwrap().write_all(bytes).unwrap();
    p.to_str().unwrap().to_string()
}

fn png_of(w: u32, h: u32, f: impl Fn(u32, u32) -> u8) -> Vec<u8> {
    let img = image::GrayImage::from_fn(w, h, |x, y| image::Luma([f(x, y)]));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

#[test]
fn check_says_what_is_wrong_with_a_drawn_world() {
    let d = temp_dir("check");
    let good = |x: u32, y: u32| match (x, y) {
        (10..=40, 20) => 128,
        (41, 20) => 255,
        _ => 0,
    };
    let f = write(&d, "good.png", &png_of(70, 70, good));
    let o = worldgen(&["check", &f]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("at level 128"));
    // any one path level in 1..=254 loads; a 3x3 target square ends the route
    let square = |x: u32, y: u32| match (x, y) {
        (41..=43, 19..=21) => 255,
        (10..=40, 20) => 150,
        _ => 0,
    };
    let f = write(&d, "square.png", &png_of(70, 70, square));
    let o = worldgen(&["check", &f]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        out.contains("at level 150") && out.contains("a line with 0 corners"),
        "{out}"
    );

    let f = write(&d, "small.png", &png_of(60, 70, good));
    check_refused(
        &["check", &f],
        "wrong size: the image is 60x70, expected 70x70",
    );
    let f = write(
        &d,
        "notarget.png",
        &png_of(70, 70, |x, y| if y == 20 && x > 5 { 128 } else { 0 }),
    );
    check_refused(&["check", &f], "no target");
    let f = write(
        &d,
        "two.png",
        &png_of(70, 70, |x, y| match (x, y) {
            (10..=20, 20) => 128,
            (21, 20) => 255,
            (10..=20, 40) => 128,
            _ => 0,
        }),
    );
    check_refused(&["check", &f], "2 pieces");
    let f = write(
        &d,
        "gray.png",
        &png_of(
            70,
            70,
            |x, y| if (x, y) == (3, 4) { 77 } else { good(x, y) },
        ),
    );
    check_refused(
        &["check", &f],
        "stray gray level 77 at pixel (3, 4) (1 such pixels): the path is already level 128",
    );
    let bytes = png_of(70, 70, good);
    let f = write(&d, "cut.png", &bytes[..bytes.len() / 2]);
    check_refused(&["check", &f], "not a readable PNG");
    let f = write(&d, "text.png", b"hello, I am not a picture");
    check_refused(&["check", &f], "not a readable PNG");
    check_refused(
        &["check", d.join("missing.png").to_str().unwrap()],
        "cannot read",
    );
}

#[test]
fn testset_command_writes_json() {
    let o = worldgen(&["testset", "standard"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let set: worldgen::TestSet = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(set.starts.len(), 33);
    let o = worldgen(&["testset", "multi-corner", "--worlds", "4", "--starts", "3"]);
    let set: worldgen::TestSet = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(set.worlds.len(), 4);
    assert!(set.starts.len() <= 12 && !set.starts.is_empty());
    check_refused(&["testset", "nonsense"], "unknown test set 'nonsense'");
    check_refused(&["testset", "multi-corner", "--worlds", "0"], "at least 1");
}

#[test]
fn testset_name_renames_the_set_and_nothing_else() {
    // validation worlds (--first) get a name of their own, so that a run
    // scoring them beside the held-out set keeps the two apart
    let args = [
        "testset",
        "multi-corner",
        "--worlds",
        "3",
        "--first",
        "1000",
    ];
    let plain: worldgen::TestSet = serde_json::from_slice(&worldgen(&args).stdout).unwrap();
    let o = worldgen(&[&args[..], &["--name", "multi-corner-validation"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let named: worldgen::TestSet = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (plain.name.as_str(), named.name.as_str()),
        ("multi-corner", "multi-corner-validation")
    );
    assert_eq!(
        worldgen::TestSet {
            name: plain.name.clone(),
            ..named
        },
        plain
    );
    check_refused(
        &["testset", "standard", "--name", ""],
        "--name: test set name ''",
    );
}

#[test]
fn datasets_check_fails_on_a_changed_byte() {
    let d = temp_dir("datasets");
    let o = worldgen(&["datasets", "--write", d.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = worldgen(&["datasets", "--check", d.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let f = d.join("sets/standard.json");
    let mut bytes = std::fs::read(&f).unwrap();
    bytes[10] ^= 1;
    std::fs::write(&f, bytes).unwrap();
    let o = worldgen(&["datasets", "--check", d.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("sets/standard.json differs"),
        "{}",
        stderr(&o)
    );
    std::fs::write(d.join("worlds/extra.png"), b"x").unwrap();
    let o = worldgen(&["datasets", "--check", d.to_str().unwrap()]);
    assert!(
        stderr(&o).contains("worlds/extra.png is not made by the generator"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn help_lists_every_option_with_an_example() {
    let o = worldgen(&["--help"]);
    assert!(o.status.success());
    let h = String::from_utf8(o.stdout).unwrap();
    for opt in [
        "--kind",
        "--seed",
        "--format",
        "--size",
        "--corners",
        "--any-angle",
        "--output",
        "testset",
        "check",
        "datasets",
    ] {
        assert!(h.contains(opt), "help lacks {opt}");
    }
    assert!(h.contains("worldgen --kind multi-corner --seed 7 > world.png"));
}

#[test]
fn testset_from_dir_names_each_bad_file() {
    let d = temp_dir("fromdir");
    for s in 1..=3u64 {
        let spec = worldgen::WorldSpec::new(
            worldgen::Kind::OneCorner,
            s,
            &worldgen::WorldParams::default(),
        )
        .unwrap();
        std::fs::write(d.join(format!("w{s}.png")), spec.generate().to_png()).unwrap();
    }
    let o = worldgen(&[
        "testset",
        "--from-dir",
        d.to_str().unwrap(),
        "--starts",
        "4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let set: worldgen::TestSet = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(set.worlds.len(), 3);
    assert!(set.starts.iter().all(|s| s.corners >= 1));
    assert!(set.starts.len() <= 12 && !set.starts.is_empty());
    std::fs::write(d.join("broken.png"), b"not a png").unwrap();
    std::fs::write(d.join("empty.png"), png_of(70, 70, |_, _| 0)).unwrap();
    let o = worldgen(&["testset", "--from-dir", d.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(o.stdout.is_empty());
    let e = stderr(&o);
    assert!(e.contains("broken.png: not a readable PNG"), "{e}");
    assert!(e.contains("empty.png: no target"), "{e}");
    assert!(e.contains("2 of 5 files are not valid worlds"), "{e}");
}
