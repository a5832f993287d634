//! Stored runs, through the real binary: `redraw` rebuilds a stored table byte
//! for byte, `pack` is deterministic and `unpack` reverses it, and a packed
//! folder is read by every command but never has new seed files mixed in.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn bench(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bench-suite"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

fn ok(args: &[&str]) -> String {
    let o = bench(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Refused with one line on stderr containing `needle`.
fn refused(args: &[&str], needle: &str) {
    let o = bench(args);
    assert!(!o.status.success(), "{args:?} succeeded");
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(e.lines().count(), 1, "{args:?}: not one line: {e}");
    assert!(e.contains(needle), "{args:?}: {e:?} lacks {needle:?}");
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bench-suite-store-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &dest);
        } else {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

fn gunzip(bytes: &[u8]) -> String {
    use std::io::Read;
    let mut text = String::new();
    flate2::read::GzDecoder::new(bytes)
        .read_to_string(&mut text)
        .unwrap();
    text
}

fn stored_fig1() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("runs/2026-12-16/fig1")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn redraw_rebuilds_the_stored_table3_byte_for_byte() {
    let d = temp_dir("table3");
    let fig1 = stored_fig1();
    for f in ["table3.md", "table3.json"] {
        std::fs::copy(fig1.join(f), d.join(f)).unwrap();
    }
    for arm in ["replay-l2", "replay-ah-l2", "prop-l2", "best"] {
        copy_dir(&fig1.join(arm), &d.join(arm));
    }
    let out = ok(&["redraw", s(&d)]);
    assert!(out.contains("redrew 1 tables and 4 run folders"), "{out}");
    for f in ["table3.md", "table3.json", "best/summary.json"] {
        assert!(
            std::fs::read(d.join(f)).unwrap() == std::fs::read(fig1.join(f)).unwrap(),
            "{f} differs from the stored one"
        );
    }
    // and everything redraw makes again is there
    for f in [
        "table3.png",
        "table3-curves.png",
        "table3-scores.csv",
        "best/report.md",
        "best/scores.csv",
        "best/train.csv",
        "best/learning_curve.png",
    ] {
        assert!(d.join(f).is_file(), "{f} not drawn");
    }
    // an arm missing its seeds is refused before anything is written
    std::fs::remove_file(d.join("prop-l2/seeds.jsonl.gz")).unwrap();
    std::fs::remove_file(d.join("table3.md")).unwrap();
    refused(&["redraw", s(&d)], "prop-l2");
    assert!(!d.join("table3.md").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn pack_is_deterministic_and_unpack_reverses_it() {
    let d = temp_dir("pack");
    let stored = stored_fig1().join("prop-l2");
    let (a, b) = (d.join("a"), d.join("b"));
    copy_dir(&stored, &a);
    ok(&["unpack", s(&a)]);
    assert!(!a.join("seeds.jsonl.gz").exists());
    let seed_files = std::fs::read_dir(a.join("seeds")).unwrap().count();
    assert_eq!(seed_files, 20);
    copy_dir(&a, &b);
    // the unpacked folder reads as the stored one did
    ok(&["redraw", s(&a)]);
    assert!(
        std::fs::read(a.join("summary.json")).unwrap()
            == std::fs::read(stored.join("summary.json")).unwrap()
    );
    ok(&["pack", s(&d)]);
    ok(&["pack", s(&b)]); // packed already: nothing changes
    let (pa, pb) = (
        std::fs::read(a.join("seeds.jsonl.gz")).unwrap(),
        std::fs::read(b.join("seeds.jsonl.gz")).unwrap(),
    );
    assert!(pa == pb, "packing the same seeds twice gave other bytes");
    // a fixed gzip header: no file name (flags 0), modification time 0
    assert_eq!(&pa[..10], &[0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 255]);
    // the same text as the stored file (written by another gzip): every float
    // read and written back to the same shortest digits
    assert_eq!(
        gunzip(&pa),
        gunzip(&std::fs::read(stored.join("seeds.jsonl.gz")).unwrap())
    );
    for f in [
        "seeds",
        "report.md",
        "scores.csv",
        "learning_curve.png",
        "learning_curve_env_steps.png",
        "learning_curve_env_steps.svg",
    ] {
        assert!(!a.join(f).exists(), "pack left {f}");
    }
    for f in ["config.json", "version.json", "summary.json"] {
        assert!(a.join(f).is_file(), "pack removed {f}");
    }
    // unpack then pack again gives the same bytes, and the same seed files
    ok(&["unpack", s(&a)]);
    let one = std::fs::read(a.join("seeds/7.json")).unwrap();
    ok(&["pack", s(&a)]);
    assert!(std::fs::read(a.join("seeds.jsonl.gz")).unwrap() == pa);
    ok(&["unpack", s(&a)]);
    assert!(std::fs::read(a.join("seeds/7.json")).unwrap() == one);
    let _ = std::fs::remove_dir_all(&d);
}

/// Regression: `pack` left the learning curve against environment steps
/// (which `redraw` draws again) in the folder.
#[test]
fn pack_drops_the_learning_curve_against_environment_steps() {
    let d = temp_dir("pack-env-steps");
    let a = d.join("a");
    let stored = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("runs/2026-12-17/multi-corner/seen-map/seen-map-mc");
    copy_dir(&stored, &a);
    ok(&["redraw", s(&a)]);
    for f in [
        "learning_curve_env_steps.png",
        "learning_curve_env_steps.svg",
    ] {
        assert!(a.join(f).is_file(), "redraw did not draw {f}");
    }
    ok(&["unpack", s(&a)]);
    ok(&["pack", s(&a)]);
    for f in [
        "learning_curve_env_steps.png",
        "learning_curve_env_steps.svg",
    ] {
        assert!(!a.join(f).exists(), "pack left {f}");
    }
    assert!(a.join("seeds.jsonl.gz").is_file());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_folder_with_both_formats_is_read_only_when_they_agree() {
    let d = temp_dir("both");
    let a = d.join("a");
    copy_dir(&stored_fig1().join("prop-l2"), &a);
    let packed = std::fs::read(a.join("seeds.jsonl.gz")).unwrap();
    ok(&["unpack", s(&a)]);
    std::fs::write(a.join("seeds.jsonl.gz"), &packed).unwrap();
    ok(&["redraw", s(&a)]);
    // one seed file changed: the two no longer agree
    let p = a.join("seeds/3.json");
    let text = std::fs::read_to_string(&p).unwrap();
    let changed = text.replacen("\"env_steps\": ", "\"env_steps\": 1", 1);
    assert_ne!(text, changed);
    std::fs::write(&p, changed).unwrap();
    refused(&["redraw", s(&a)], "both seeds/ and seeds.jsonl.gz");
    refused(&["pack", s(&a)], "both seeds/ and seeds.jsonl.gz");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_packed_run_is_resummarised_when_complete_and_refused_when_more_seeds_are_asked() {
    let d = temp_dir("resume");
    let out = d.join("r");
    let run = |seeds: &str| {
        vec![
            "run".to_string(),
            "--agent".into(),
            "best".into(),
            "--seeds".into(),
            seeds.into(),
            "--episodes".into(),
            "5".into(),
            "--quiet".into(),
            "--out".into(),
            s(&out).into(),
        ]
    };
    fn args(v: &[String]) -> Vec<&str> {
        v.iter().map(String::as_str).collect()
    }
    ok(&args(&run("0..2")));
    let summary = std::fs::read(out.join("summary.json")).unwrap();
    let seed_file = std::fs::read(out.join("seeds/1.json")).unwrap();
    ok(&["pack", s(&out)]);
    let stdout = ok(&args(&run("0..2")));
    assert!(stdout.contains("0 runs in"), "{stdout}");
    assert!(std::fs::read(out.join("summary.json")).unwrap() == summary);
    assert!(
        !out.join("seeds").exists(),
        "a seeds/ folder beside the packed file"
    );
    refused(&args(&run("0..3")), "bench-suite unpack");
    assert!(!out.join("seeds").exists());
    // unpacked, its seed files are the run's to the byte, and it trains the
    // new seed beside the old ones
    ok(&["unpack", s(&out)]);
    assert!(std::fs::read(out.join("seeds/1.json")).unwrap() == seed_file);
    let stdout = ok(&args(&run("0..3")));
    assert!(stdout.contains("1 runs in"), "{stdout}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_run_on_a_png_world_still_matches_after_its_folder_and_world_are_moved() {
    let d = temp_dir("moved");
    let world = worldgen::WorldSpec::static_world().generate();
    let (first, second) = (d.join("first"), d.join("second"));
    std::fs::create_dir_all(first.join("worlds")).unwrap();
    std::fs::write(first.join("worlds/w.png"), world.to_png()).unwrap();
    let set = worldgen::TestSet::from_worlds(
        "mine",
        "starts on my world",
        vec![(
            worldgen::testset::WorldSource::File("w.png".into()),
            world.clone(),
        )],
        worldgen::testset::StartFilter::Any,
        Some(3),
    )
    .unwrap();
    std::fs::write(first.join("worlds/set.json"), set.to_json()).unwrap();
    let run = |root: &Path, seeds: &str| {
        ok(&[
            "run",
            "--world",
            s(&root.join("worlds/w.png")),
            "--testset",
            s(&root.join("worlds/set.json")),
            "--seeds",
            seeds,
            "--episodes",
            "3",
            "--quiet",
            "--out",
            s(&root.join("r")),
        ])
    };
    run(&first, "0..1");
    let c: serde_json::Value =
        serde_json::from_slice(&std::fs::read(first.join("r/config.json")).unwrap()).unwrap();
    assert_eq!(c["train"]["file"]["path"], "../worlds/w.png");
    std::fs::rename(&first, &second).unwrap();
    let stdout = run(&second, "0..2");
    assert!(stdout.contains("1 runs in"), "{stdout}");
    // and it redraws where it lies now (the world found by the config's path)
    ok(&["redraw", s(&second.join("r"))]);
    assert!(second.join("r/start_map.png").is_file());
    let _ = std::fs::remove_dir_all(&d);
}
