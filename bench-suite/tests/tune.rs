//! `bench-suite tune`, run as a user would, on tiny searches.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn bench(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bench-suite"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bench-suite-tune-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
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

/// Bad input: a non-zero exit, one line on stderr containing `needle`, and
/// nothing created at `out`.
fn check_refused(args: &[&str], needle: &str, out: &Path) {
    let o = bench(args);
    assert!(!o.status.success(), "{args:?} succeeded");
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(e.lines().count(), 1, "{args:?}: not one line: {e}");
    assert!(e.contains(needle), "{args:?}: {e:?} lacks {needle:?}");
    assert!(!out.exists(), "{args:?} created {}", out.display());
}

const SPACE: &str =
    r#"{"optimizer.lr": {"log-uniform": [1e-5, 1e-2]}, "dqn.batch_size": {"choice": [16, 32]}}"#;

fn space(d: &Path) -> String {
    let p = d.join("space.json");
    std::fs::write(&p, SPACE).unwrap();
    p.to_string_lossy().into_owned()
}

/// The trials of a `tune.json` without their folders (which differ between
/// searches), in the order written.
fn trials(dir: &Path) -> Vec<serde_json::Value> {
    let mut t = json(&dir.join("tune.json"))["trials"]
        .as_array()
        .unwrap()
        .clone();
    for r in &mut t {
        r.as_object_mut().unwrap().remove("dir");
    }
    t
}

#[test]
fn random_search_scores_on_validation_only_writes_the_best_config_and_resumes() {
    let d = temp_dir("random");
    let s = space(&d);
    let out = d.join("search");
    let o = out.to_str().unwrap();
    let args = [
        "tune",
        "best",
        "--space",
        &s,
        "--trials",
        "3",
        "--seeds",
        "0..1",
        "--episodes",
        "15",
        "--validation-worlds",
        "3",
        "--threads",
        "2",
        "--out",
        o,
        "-q",
    ];
    let stdout = ok(&args);
    assert!(stdout.contains("Best: trial"), "{stdout}");
    let record = json(&out.join("tune.json"));
    let ts = record["trials"].as_array().unwrap();
    assert_eq!(ts.len(), 3);
    for t in ts {
        // each trial is a run folder scored on the validation set and nothing else
        let dir = PathBuf::from(t["dir"].as_str().unwrap());
        let summary = json(&dir.join("summary.json"));
        let sets: Vec<&String> = summary["sets"].as_object().unwrap().keys().collect();
        assert_eq!(sets, ["multi-corner-validation"], "{}", dir.display());
        let config = json(&dir.join("config.json"));
        assert_eq!(config["config"]["episodes"], 15);
    }
    // the best has the highest validation success, ties to the lower trial
    let best = &record["best"];
    let top = ts
        .iter()
        .map(|t| t["success_mean"].as_f64().unwrap())
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(best["success_mean"].as_f64().unwrap(), top);
    // best.json is that trial's config, a file `--agent` takes
    let cfg = json(&out.join("best.json"));
    assert_eq!(cfg["dqn"]["batch_size"], best["values"]["dqn.batch_size"]);
    let lr = cfg["optimizer"]["lr"].as_f64().unwrap();
    let drawn = best["values"]["optimizer.lr"].as_f64().unwrap();
    assert!(((lr - drawn) / drawn).abs() < 1e-6, "{lr} vs {drawn}");
    let run = d.join("run");
    ok(&[
        "run",
        "--agent",
        out.join("best.json").to_str().unwrap(),
        "--world",
        "multi-corner",
        "--seeds",
        "0..1",
        "--episodes",
        "3",
        "--out",
        run.to_str().unwrap(),
        "-q",
    ]);
    assert!(json(&run.join("summary.json"))["sets"]["multi-corner"].is_object());
    // resuming retrains nothing and writes the same record
    let before = std::fs::read(out.join("tune.json")).unwrap();
    let seed_file = PathBuf::from(ts[0]["dir"].as_str().unwrap()).join("seeds/0.json");
    let stamp = std::fs::metadata(&seed_file).unwrap().modified().unwrap();
    ok(&args);
    assert_eq!(std::fs::read(out.join("tune.json")).unwrap(), before);
    assert_eq!(
        std::fs::metadata(&seed_file).unwrap().modified().unwrap(),
        stamp
    );
    // another space in the same folder is refused
    let mut other = args.to_vec();
    other[5] = "4";
    let o2 = bench(&other);
    assert!(!o2.status.success());
    assert!(String::from_utf8_lossy(&o2.stderr).contains("other settings"));
}

#[test]
fn successive_halving_retrains_the_best_half_with_the_larger_budget_and_shards_agree() {
    let d = temp_dir("halving");
    let s = space(&d);
    let whole = d.join("whole");
    let common = |out: &Path| -> Vec<String> {
        [
            "tune",
            "best",
            "--space",
            &s,
            "--trials",
            "4",
            "--method",
            "halving",
            "--rungs",
            "2",
            "--eta",
            "2",
            "--seeds",
            "0..1",
            "--episodes",
            "12",
            "--validation-worlds",
            "2",
            "--out",
            out.to_str().unwrap(),
            "-q",
        ]
        .map(String::from)
        .to_vec()
    };
    let args = common(&whole);
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(&argv);
    let ts = trials(&whole);
    let rung =
        |k: u64| -> Vec<&serde_json::Value> { ts.iter().filter(|t| t["rung"] == k).collect() };
    assert_eq!(rung(0).len(), 4);
    assert!(rung(0).iter().all(|t| t["episodes"] == 6));
    assert_eq!(rung(1).len(), 2);
    assert!(rung(1).iter().all(|t| t["episodes"] == 12));
    // the promoted two are the best two of rung 0 (ties to the lower trial)
    let mut r0: Vec<(f64, u64)> = rung(0)
        .iter()
        .map(|t| {
            (
                t["success_mean"].as_f64().unwrap(),
                t["trial"].as_u64().unwrap(),
            )
        })
        .collect();
    r0.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut want: Vec<u64> = r0[..2].iter().map(|x| x.1).collect();
    want.sort_unstable();
    let got: Vec<u64> = rung(1)
        .iter()
        .map(|t| t["trial"].as_u64().unwrap())
        .collect();
    let mut got_sorted = got.clone();
    got_sorted.sort_unstable();
    assert_eq!(got_sorted, want);
    for t in &want {
        assert!(whole
            .join(format!("rung-1/trial-{t:03}/seeds/0.json"))
            .is_file());
    }
    // two shards, then the command again, give the same search
    let sharded = d.join("sharded");
    for shard in ["0/2", "1/2"] {
        let mut a = common(&sharded);
        a.extend(["--shard".to_string(), shard.to_string()]);
        let argv: Vec<&str> = a.iter().map(String::as_str).collect();
        let stdout = ok(&argv);
        assert!(stdout.contains("other shards"), "{shard}: {stdout}");
    }
    let a = common(&sharded);
    let argv: Vec<&str> = a.iter().map(String::as_str).collect();
    ok(&argv);
    assert_eq!(trials(&sharded), ts);
}

#[test]
fn bad_searches_are_refused_with_one_line_before_anything_is_written() {
    let d = temp_dir("bad");
    let s = space(&d);
    let out = d.join("never");
    let o = out.to_str().unwrap();
    let base = |extra: &[&'static str]| -> Vec<String> {
        let mut v: Vec<String> = ["tune", "best", "--space", &s, "--trials", "2", "--out", o]
            .map(String::from)
            .to_vec();
        v.extend(extra.iter().map(|x| x.to_string()));
        v
    };
    let check = |args: Vec<String>, needle: &str| {
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        check_refused(&argv, needle, &out);
    };
    check(base(&["--world", "static"]), "random worlds");
    check(base(&["--method", "grid"]), "--method");
    check(base(&["--rungs", "1"]), "--rungs");
    let mut a = base(&[]);
    a[1] = "bestest".into();
    check(a, "bestest");
    let mut a = base(&[]);
    a[5] = "0".into();
    check(a, "--trials");
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_string_lossy().into_owned()
    };
    for (name, text, needle) in [
        (
            "nofield.json",
            r#"{"optimizer.rate": {"uniform": [0, 1]}}"#,
            "optimizer.rate",
        ),
        (
            "range.json",
            r#"{"optimizer.lr": {"uniform": [1, 0]}}"#,
            "lo < hi",
        ),
        (
            "dist.json",
            r#"{"optimizer.lr": {"normal": [0, 1]}}"#,
            "search space",
        ),
        ("broken.json", r#"{"optimizer.lr": "#, "search space"),
        (
            "invalid.json",
            r#"{"dqn.gamma": {"uniform": [2, 3]}}"#,
            "trial 0",
        ),
    ] {
        let mut a = base(&[]);
        a[3] = write(name, text);
        check(a, needle);
    }
    let mut a = base(&[]);
    a[3] = d.join("missing.json").to_string_lossy().into_owned();
    check(a, "missing.json");
}
