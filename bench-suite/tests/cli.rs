//! The real `bench-suite` binary, run as a user would, on short runs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn bench(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bench-suite"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bench-suite-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Bad input: exit code non-zero, one line on stderr containing `needle`, and
/// nothing created at `out`.
fn check_refused(args: &[&str], needle: &str, out: Option<&Path>) {
    let o = bench(args);
    assert!(!o.status.success(), "{args:?} succeeded");
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{args:?}: not one line: {e}");
    assert!(e.contains(needle), "{args:?}: {e:?} lacks {needle:?}");
    if let Some(out) = out {
        assert!(!out.exists(), "{args:?} created {}", out.display());
    }
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

#[test]
fn run_writes_the_documented_files_and_resume_skips_finished_seeds() {
    let d = temp_dir("run");
    let out = d.join("r");
    let o = bench(&[
        "run",
        "--agent",
        "best",
        "--seeds",
        "0..2",
        "--episodes",
        "40",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "config.json",
        "version.json",
        "seeds/0.json",
        "seeds/1.json",
        "summary.json",
        "summary.csv",
        "report.md",
        "learning_curve.png",
        "learning_curve.svg",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let s = json(&out.join("summary.json"));
    assert_eq!(s["agent"], "best");
    assert_eq!(s["seeds"], serde_json::json!([0, 1]));
    for set in ["standard", "corner", "above", "below"] {
        let t = &s["sets"][set];
        let m = t["success_mean"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&m), "{set}: {m}");
        assert!(t["success_std"].as_f64().is_some() && t["success_iqm"].as_f64().is_some());
        assert!(t.get("steps_mean").is_some());
    }
    assert!(s["env_steps"].as_u64().unwrap() > 0 && s["wall_s"].as_f64().unwrap() > 0.0);
    let stdout = String::from_utf8(o.stdout).unwrap();
    assert!(stdout.contains("| standard | 33 |"), "{stdout}");

    let before = std::fs::read(out.join("seeds/0.json")).unwrap();
    let o = bench(&[
        "run",
        "--agent",
        "best",
        "--seeds",
        "0..3",
        "--episodes",
        "40",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "--quiet printed {}", stderr(&o));
    assert!(
        String::from_utf8(o.stdout).unwrap().contains("1 runs in"),
        "one new seed only"
    );
    assert_eq!(
        std::fs::read(out.join("seeds/0.json")).unwrap(),
        before,
        "a finished seed was rewritten"
    );
    assert_eq!(
        json(&out.join("summary.json"))["seeds"],
        serde_json::json!([0, 1, 2])
    );

    // another config in the same folder is refused and touches nothing
    let o = bench(&[
        "run",
        "--agent",
        "prop",
        "--seeds",
        "0..1",
        "--episodes",
        "40",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("another config"), "{}", stderr(&o));
    assert_eq!(
        json(&out.join("summary.json"))["seeds"],
        serde_json::json!([0, 1, 2])
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let d = temp_dir("threads");
    let (a, b) = (d.join("one"), d.join("two"));
    for (dir, t) in [(&a, "1"), (&b, "2")] {
        let o = bench(&[
            "run",
            "--seeds",
            "0..2",
            "--episodes",
            "30",
            "--threads",
            t,
            "--quiet",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for s in ["0", "1"] {
        let mut x = json(&a.join(format!("seeds/{s}.json")));
        let mut y = json(&b.join(format!("seeds/{s}.json")));
        x["wall_s"] = 0.into();
        y["wall_s"] = 0.into();
        assert_eq!(x, y, "seed {s} differs between 1 and 2 threads");
    }
}

#[test]
fn results_do_not_depend_on_the_kernel_path_and_version_json_names_it() {
    let d = temp_dir("kernels");
    let (a, b) = (d.join("fastest"), d.join("portable"));
    for (dir, kernels) in [(&a, None), (&b, Some("portable"))] {
        let mut args = vec!["run", "--seeds", "0..1", "--episodes", "20", "--quiet"];
        if let Some(k) = kernels {
            args.extend(["--kernels", k]);
        }
        args.extend(["--out", dir.to_str().unwrap()]);
        let o = bench(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let mut x = json(&a.join("seeds/0.json"));
    let mut y = json(&b.join("seeds/0.json"));
    x["wall_s"] = 0.into();
    y["wall_s"] = 0.into();
    assert_eq!(
        x, y,
        "the portable path trained other bits than the fastest"
    );
    assert_eq!(json(&b.join("version.json"))["kernels"], "portable");
    let fastest = json(&a.join("version.json"))["kernels"].clone();
    assert!(
        ["avx512", "avx2-fma", "portable"].contains(&fastest.as_str().unwrap()),
        "{fastest}"
    );
    // an unknown path is refused before anything is written
    let c = d.join("bad");
    let o = bench(&["run", "--kernels", "sse9", "--out", c.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "a usage error");
    let err = stderr(&o);
    assert!(
        err.contains("invalid value 'sse9' for '--kernels <PATH>': unknown path")
            && err.contains("portable"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!c.exists());
}

#[test]
fn shards_merge_into_the_whole_sweep() {
    let d = temp_dir("shards");
    let dirs: Vec<PathBuf> = (0..2).map(|i| d.join(format!("shard-{i}"))).collect();
    for (i, dir) in dirs.iter().enumerate() {
        let shard = format!("{i}/2");
        let o = bench(&[
            "run",
            "--seeds",
            "0..3",
            "--episodes",
            "30",
            "--quiet",
            "--shard",
            &shard,
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(
        json(&dirs[0].join("summary.json"))["seeds"],
        serde_json::json!([0, 2])
    );
    assert_eq!(
        json(&dirs[1].join("summary.json"))["seeds"],
        serde_json::json!([1])
    );
    let merged = d.join("merged");
    let o = bench(&[
        "merge",
        dirs[0].to_str().unwrap(),
        dirs[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        json(&merged.join("summary.json"))["seeds"],
        serde_json::json!([0, 1, 2])
    );
    // the merged seed files are the shards' seed files, byte for byte (merge
    // used to re-serialise what it parsed, changing last digits)
    for (s, shard) in [(0, 0), (1, 1), (2, 0)] {
        let name = format!("seeds/{s}.json");
        assert_eq!(
            std::fs::read(merged.join(&name)).unwrap(),
            std::fs::read(dirs[shard].join(&name)).unwrap(),
            "{name}"
        );
    }
    // a shard whose seed differs in any field but the wall time is refused
    // (merge used to compare two fields only)
    let p = dirs[1].join("seeds/1.json");
    let mut v = json(&p);
    v["wall_s"] = 123.0.into();
    std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
    let again = |dirs: &[PathBuf]| {
        bench(&[
            "merge",
            dirs[0].to_str().unwrap(),
            dirs[1].to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ])
    };
    let o = again(&dirs);
    assert!(
        o.status.success(),
        "wall time alone differs: {}",
        stderr(&o)
    );
    v["learn_steps"] = (v["learn_steps"].as_u64().unwrap() + 1).into();
    std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
    let o = again(&dirs);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("seed 1 of") && e.contains("differs"), "{e}");
}

#[test]
fn a_diverging_run_is_recorded_not_a_crash() {
    let d = temp_dir("diverge");
    let cfg = d.join("wild.json");
    std::fs::write(
        &cfg,
        r#"{"optimizer": {"lr": 5.0}, "divergence_q": 20.0, "dqn": {"learning_starts": 50}}"#,
    )
    .unwrap();
    let out = d.join("r");
    let o = bench(&[
        "run",
        "--agent",
        cfg.to_str().unwrap(),
        "--seeds",
        "0..1",
        "--episodes",
        "60",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = json(&out.join("seeds/0.json"));
    assert_eq!(s["diverged"], true, "{s}");
    assert_eq!(
        json(&out.join("summary.json"))["diverged"],
        serde_json::json!([0])
    );
    assert_eq!(json(&out.join("summary.json"))["agent"], "wild");
}

#[test]
fn bad_input_is_refused_with_one_line_and_no_folder() {
    let d = temp_dir("bad");
    let out = d.join("never");
    let o = out.to_str().unwrap();
    check_refused(
        &["run", "--agent", "bestest", "--out", o],
        "bestest",
        Some(&out),
    );
    check_refused(&["run", "--seeds", "5..5", "--out", o], "empty", Some(&out));
    check_refused(&["run", "--seeds", "x", "--out", o], "--seeds", Some(&out));
    check_refused(
        &["run", "--shard", "3/3", "--out", o],
        "--shard",
        Some(&out),
    );
    check_refused(
        &["run", "--world", "maze", "--out", o],
        "unknown --world",
        Some(&out),
    );
    check_refused(
        &["run", "--episodes", "0", "--out", o],
        "--episodes",
        Some(&out),
    );
    check_refused(&["run", "--bogus"], "--bogus", None);
    let bad = d.join("bad.json");
    std::fs::write(&bad, r#"{"network": {"hiden": [64]}}"#).unwrap();
    check_refused(
        &["run", "--agent", bad.to_str().unwrap(), "--out", o],
        "hiden",
        Some(&out),
    );
    std::fs::write(&bad, r#"{"episodes": "#).unwrap();
    check_refused(
        &["run", "--agent", bad.to_str().unwrap(), "--out", o],
        "bad.json",
        Some(&out),
    );
    check_refused(
        &[
            "run",
            "--agent",
            d.join("missing.json").to_str().unwrap(),
            "--out",
            o,
        ],
        "cannot read",
        Some(&out),
    );
    check_refused(
        &["experiment", "table9", "--out", o],
        "unknown experiment",
        Some(&out),
    );
    check_refused(
        &["merge", d.to_str().unwrap(), "--out", o],
        "run folder",
        Some(&out),
    );
}

#[test]
fn extra_test_sets_from_files_are_scored() {
    let d = temp_dir("testset");
    let set = worldgen::TestSet::builtin(
        "one-corner",
        worldgen::testset::GeneratedSize {
            worlds: 2,
            starts: 3,
            first: 0,
        },
        &worldgen::WorldParams::default(),
    )
    .unwrap();
    let f = d.join("mine.json");
    std::fs::write(&f, set.to_json()).unwrap();
    let out = d.join("r");
    let o = bench(&[
        "run",
        "--seeds",
        "0..1",
        "--episodes",
        "20",
        "--quiet",
        "--testset",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["sets"]["one-corner"]["starts"], 6);
}

#[test]
fn checkpoints_are_written_on_request_and_load_back() {
    let d = temp_dir("ckpt");
    let out = d.join("r");
    let o = bench(&[
        "run",
        "--seeds",
        "0..1",
        "--episodes",
        "50",
        "--quiet",
        "--checkpoints",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(out.join("checkpoints/0-50.ckpt")).unwrap();
    let c = agent::Checkpoint::from_bytes(&bytes).unwrap();
    assert_eq!((c.seed, c.episode), (0, 50));
    assert_eq!(c.config.episodes, 50);
    // without the flag none are written
    let out2 = d.join("r2");
    let o = bench(&[
        "run",
        "--seeds",
        "0..1",
        "--episodes",
        "20",
        "--quiet",
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(!out2.join("checkpoints").exists());
}

#[test]
fn generalization_refuses_bad_arguments_before_writing_anything() {
    let d = temp_dir("gen-bad");
    let out = d.join("never");
    let o = out.to_str().unwrap();
    let g = |extra: &[&str]| {
        let mut v = vec!["experiment", "generalization", "--out", o];
        v.extend_from_slice(extra);
        v.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let refused = |extra: &[&str], needle: &str| {
        let args = g(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        check_refused(&args, needle, Some(&out));
    };
    refused(&[], "needs --kind");
    refused(&["--kind", "static"], "--kind 'static'");
    refused(&["--kind", "maze"], "--kind 'maze'");
    refused(&["--kind", "one-corner", "--any-angle"], "--any-angle");
    refused(
        &["--kind", "one-corner", "--variants", "best,bogus"],
        "bogus",
    );
    refused(&["--kind", "one-corner", "--variants", "oracle"], "presets");
    refused(&["--kind", "one-corner", "--episodes", "0"], "--episodes");
    check_refused(
        &["experiment", "table1", "--kind", "one-corner", "--out", o],
        "generalization experiment only",
        Some(&out),
    );
}

#[test]
fn generalization_scores_every_point_on_held_out_and_training_worlds() {
    let d = temp_dir("gen");
    let o = d.to_str().unwrap();
    let args = [
        "experiment",
        "generalization",
        "--kind",
        "one-corner",
        "--variants",
        "best",
        "--seeds",
        "0..1",
        "--episodes",
        "3",
        "--quiet",
        "--out",
        o,
    ];
    let r = bench(&args);
    assert!(r.status.success(), "{}", stderr(&r));
    let base = d.join("generalization-one-corner");
    for f in [
        "generalization.md",
        "generalization.png",
        "generalization.json",
    ] {
        assert!(base.join(f).is_file(), "{f} missing");
    }
    // 1 seed of 3 episodes: the table says it cannot be set beside the report
    let md = std::fs::read_to_string(base.join("generalization.md")).unwrap();
    assert!(
        md.contains("**Not comparable with the report: 1 seeds of 3 episodes per arm, the report's tables have 20 seeds of 1000 episodes.**"),
        "{md}"
    );
    assert!(json(&base.join("generalization.json"))["not_comparable"].is_string());
    // the experiment's tidy scores: every arm's final rows, named VARIANT/POINT
    let (h, scores) = read_csv(&base.join("generalization-scores.csv"));
    let (agent, fin) = (column(&h, "agent"), column(&h, "final"));
    let mut named: Vec<&str> = scores
        .iter()
        .filter(|r| r[fin] == "true")
        .map(|r| r[agent].as_str())
        .collect();
    named.dedup();
    assert_eq!(
        named,
        [
            "best/1",
            "best/10",
            "best/100",
            "best/1000",
            "best/fresh",
            "random",
            "oracle",
            "follow"
        ]
    );
    let table = json(&base.join("generalization.json"));
    // the table records the command that made it, for `bench-suite redraw`
    assert_eq!(table["command"]["experiment"], "generalization");
    assert_eq!(table["command"]["kind"], "one-corner");
    assert_eq!(table["command"]["variants"], serde_json::json!(["best"]));
    let rows = table["rows"].as_array().unwrap();
    let names: Vec<String> = rows
        .iter()
        .map(|r| {
            format!(
                "{}/{}",
                r["variant"].as_str().unwrap(),
                r["train_worlds"].as_str().unwrap()
            )
        })
        .collect();
    assert_eq!(
        names,
        [
            "best/1",
            "best/10",
            "best/100",
            "best/1000",
            "best/fresh",
            "random/-",
            "oracle/-",
            "follow/-"
        ]
    );
    for r in &rows[..5] {
        let h = r["heldout"]["success_mean"].as_f64().unwrap();
        let t = r["train"]["success_mean"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&h) && (0.0..=1.0).contains(&t), "{r}");
        // the held-out set: 100 worlds x up to 10 starts
        let starts = r["heldout"]["starts"].as_u64().unwrap();
        assert!(starts > 900 && starts <= 1000, "{starts}");
    }
    // up to 1000 starts from the first 100 training worlds: 1 world gives more
    // than 10 starts, 10 give up to 100 each, 100 or more give 10 each
    let train_starts = |i: usize| rows[i]["train"]["starts"].as_u64().unwrap();
    assert!(train_starts(0) > 10, "{}", train_starts(0));
    for i in 1..4 {
        assert!(
            train_starts(i) <= 1000 && train_starts(i) > 900,
            "{i}: {}",
            train_starts(i)
        );
    }
    // fresh: the 3 worlds of its 3 episodes
    assert!(train_starts(4) > 30 && train_starts(4) <= 1000);
    // the reference policies have no training worlds; oracle and follow solve all
    for r in &rows[5..] {
        assert!(r["train"].is_null());
    }
    assert_eq!(rows[6]["heldout"]["success_mean"].as_f64(), Some(1.0));
    assert_eq!(rows[7]["heldout"]["success_mean"].as_f64(), Some(1.0));
    // fresh training worlds are met in order, one per episode
    let c = json(&base.join("best/fresh/config.json"));
    assert_eq!(c["config"]["world_order"], "in-order");
    let c = json(&base.join("best/n-10/config.json"));
    assert_eq!(c["config"]["world_order"], "uniform");
    // a second call resumes every finished run
    let again = bench(&args);
    assert!(again.status.success());
    let text = String::from_utf8_lossy(&again.stdout);
    assert!(text.contains("0 runs trained now"), "{text}");
    // redraw rebuilds the table from what it records, byte for byte
    let before: Vec<Vec<u8>> = ["generalization.md", "generalization.json"]
        .iter()
        .map(|f| std::fs::read(base.join(f)).unwrap())
        .collect();
    let r = bench(&["redraw", o]);
    assert!(r.status.success(), "{}", stderr(&r));
    for (f, b) in ["generalization.md", "generalization.json"]
        .iter()
        .zip(&before)
    {
        assert!(&std::fs::read(base.join(f)).unwrap() == b, "{f} changed");
    }
}

#[test]
fn a_world_from_a_png_file_trains_with_its_test_set_and_is_checked_on_resume() {
    use worldgen::testset::{StartFilter, WorldSource};
    let d = temp_dir("pngworld");
    let world = worldgen::WorldSpec::new(worldgen::Kind::OneCorner, 5, &Default::default())
        .unwrap()
        .generate();
    let png = d.join("mine.png");
    std::fs::write(&png, world.to_png()).unwrap();
    // the test set names a copy, so that only the training world changes below
    let copy = d.join("copy.png");
    std::fs::write(&copy, world.to_png()).unwrap();
    let set = worldgen::TestSet::from_worlds(
        "mine",
        "starts on my world",
        vec![(
            WorldSource::File(copy.to_str().unwrap().into()),
            world.clone(),
        )],
        StartFilter::Any,
        Some(5),
    )
    .unwrap();
    let set_file = d.join("mine.json");
    std::fs::write(&set_file, set.to_json()).unwrap();
    let out = d.join("r");
    let (p, s, o) = (
        png.to_str().unwrap(),
        set_file.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    // without a test set there is nothing to score
    check_refused(&["run", "--world", p, "--out", o], "--testset", Some(&out));
    check_refused(
        &[
            "run",
            "--world",
            d.join("none.png").to_str().unwrap(),
            "--testset",
            s,
            "--out",
            o,
        ],
        "none.png",
        Some(&out),
    );
    let args = [
        "run",
        "--world",
        p,
        "--testset",
        s,
        "--seeds",
        "0..1",
        "--episodes",
        "5",
        "--quiet",
        "--out",
        o,
    ];
    let r = bench(&args);
    assert!(r.status.success(), "{}", stderr(&r));
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["sets"]["mine"]["starts"], 5);
    let c = json(&out.join("config.json"));
    assert_eq!(c["train"]["file"]["sha256"], world.sha256().as_str());
    // the training world's file changed under the run folder: its sha256 is in
    // the folder's config, so the folder is refused
    let other = worldgen::WorldSpec::new(worldgen::Kind::OneCorner, 6, &Default::default())
        .unwrap()
        .generate();
    std::fs::write(&png, other.to_png()).unwrap();
    let r = bench(&[
        "run",
        "--world",
        p,
        "--testset",
        s,
        "--seeds",
        "1..2",
        "--episodes",
        "5",
        "--quiet",
        "--out",
        o,
    ]);
    assert!(!r.status.success());
    let e = stderr(&r);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("another config"), "{e}");
}

#[test]
fn a_run_on_one_world_maps_success_from_every_valid_start() {
    let d = temp_dir("startmap");
    let out = d.join("r");
    let o = bench(&[
        "run",
        "--agent",
        "follow",
        "--seeds",
        "0..2",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let world = worldgen::WorldSpec::static_world().generate();
    let valid = worldgen::valid_starts(&world, 7);
    for seed in 0..2 {
        let m = &json(&out.join(format!("seeds/{seed}.json")))["start_map"];
        let rows: Vec<String> = serde_json::from_value(m["rows"].clone()).unwrap();
        assert_eq!(rows.len(), 70);
        // one character per cell: every valid start is marked, nothing else
        for (y, row) in rows.iter().enumerate() {
            assert_eq!(row.len(), 70);
            for (x, c) in row.chars().enumerate() {
                let p = glam::IVec2::new(x as i32, y as i32);
                let want = if valid.contains(&p) { '1' } else { '.' };
                // the path follower reaches the target from every start
                assert_eq!(c, want, "({x}, {y})");
            }
        }
    }
    assert!(out.join("start_map.png").exists());
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let line = format!(
        "({} starts; `start_map.png` shows where): success 1.00 ± 0.00 over 2 seeds",
        valid.len()
    );
    assert!(report.contains(&line), "{report}");

    // a learned agent gets one too; runs on many worlds have none
    let o = bench(&[
        "run",
        "--agent",
        "best",
        "--seeds",
        "0..1",
        "--episodes",
        "5",
        "--out",
        d.join("b").to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = &json(&d.join("b/seeds/0.json"))["start_map"];
    let marked: usize = (0..70)
        .map(|y| m["rows"][y].as_str().unwrap().matches(['0', '1']).count())
        .sum();
    assert_eq!(marked, valid.len());
    let o = bench(&[
        "run",
        "--agent",
        "follow",
        "--world",
        "one-corner",
        "--train-worlds",
        "3",
        "--seeds",
        "0..1",
        "--out",
        d.join("m").to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(json(&d.join("m/seeds/0.json")).get("start_map").is_none());
    assert!(!d.join("m/start_map.png").exists());
}

/// Reads a CSV file as (header, rows of cells) with the csv crate.
fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rd = csv::Reader::from_path(p).unwrap();
    let header = rd.headers().unwrap().iter().map(String::from).collect();
    let rows = rd
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

#[test]
fn a_run_writes_tidy_tables_and_its_config_json_reruns_it() {
    let d = temp_dir("rerun");
    let (r1, r2) = (d.join("r1"), d.join("r2"));
    let o = bench(&[
        "run",
        "--agent",
        "best",
        "--seeds",
        "0..2",
        "--episodes",
        "30",
        "--out",
        r1.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));

    // scores.csv: a final row per (seed, set) with the run's own step count
    let (h, rows) = read_csv(&r1.join("scores.csv"));
    let (seed, set, fin, steps) = (
        column(&h, "seed"),
        column(&h, "test_set"),
        column(&h, "final"),
        column(&h, "env_steps"),
    );
    for s in 0..2u64 {
        let seed_file = json(&r1.join(format!("seeds/{s}.json")));
        let finals: Vec<&Vec<String>> = rows
            .iter()
            .filter(|r| r[seed] == s.to_string() && r[fin] == "true")
            .collect();
        let mut sets: Vec<&str> = finals.iter().map(|r| r[set].as_str()).collect();
        sets.sort();
        assert_eq!(sets, ["above", "below", "corner", "standard"]);
        for r in finals {
            assert_eq!(r[steps], seed_file["env_steps"].to_string());
        }
    }
    // train.csv: 3 blocks of 10 episodes per seed, ending at the run's steps
    let (h, rows) = read_csv(&r1.join("train.csv"));
    assert_eq!(rows.len(), 6);
    let (seed, episode, steps) = (
        column(&h, "seed"),
        column(&h, "episode"),
        column(&h, "env_steps"),
    );
    for s in 0..2u64 {
        let last = rows.iter().rfind(|r| r[seed] == s.to_string()).unwrap();
        assert_eq!(last[episode], "30");
        let seed_file = json(&r1.join(format!("seeds/{s}.json")));
        assert_eq!(last[steps], seed_file["env_steps"].to_string());
    }

    // the run's config.json reruns it: same config, same results
    let cfg = r1.join("config.json");
    let o = bench(&[
        "run",
        "--agent",
        cfg.to_str().unwrap(),
        "--seeds",
        "0..2",
        "--out",
        r2.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&r2.join("config.json")), json(&cfg));
    for s in 0..2 {
        let strip = |p: PathBuf| {
            let mut v = json(&p);
            v.as_object_mut().unwrap().remove("wall_s");
            v
        };
        assert_eq!(
            strip(r1.join(format!("seeds/{s}.json"))),
            strip(r2.join(format!("seeds/{s}.json")))
        );
    }
    // ... and names its own training worlds
    check_refused(
        &[
            "run",
            "--agent",
            cfg.to_str().unwrap(),
            "--world",
            "one-corner",
            "--out",
            d.join("r3").to_str().unwrap(),
        ],
        "names its training worlds",
        Some(&d.join("r3")),
    );

    // `show` prints a preset's config, which `--agent` takes back
    let o = bench(&["show", "best"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut shown: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    shown["episodes"] = serde_json::json!(30);
    assert_eq!(shown, json(&cfg)["config"]);
    let o = bench(&["show", "prop", "--base", "text"]);
    let text_prop: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(text_prop["optimizer"]["lr"], serde_json::json!(0.0001));
    check_refused(&["show", "bset"], "bset", None);
}

/// `version.json` names the commit the binary was built from, also when the run
/// starts in a folder outside the repository (it used to record the git state
/// of the current folder: null outside a repository, another one's inside).
#[test]
fn version_json_names_the_build_commit_from_any_folder() {
    let d = temp_dir("provenance");
    let out = d.join("r");
    let o = Command::new(env!("CARGO_BIN_EXE_bench-suite"))
        .args([
            "run",
            "--seeds",
            "0..1",
            "--episodes",
            "5",
            "--quiet",
            "--out",
            "r",
        ])
        .current_dir(&d)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs");
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&out.join("version.json"));
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let head = Command::new("git")
        .arg("-C")
        .arg(repo)
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    match head {
        // built from a git checkout: its HEAD at build time, which is HEAD now
        // (cargo rebuilds the binary when HEAD moves)
        Some(h) => {
            assert_eq!(v["commit"], h.as_str(), "{v}");
            assert!(v["git"].as_str().unwrap().len() >= 7, "{v}");
            assert!(v["dirty"].is_boolean(), "{v}");
        }
        None => assert!(v["commit"].is_null() && v["dirty"].is_null(), "{v}"),
    }
    assert!(
        ["debug", "release"].contains(&v["profile"].as_str().unwrap()),
        "{v}"
    );
    assert_eq!(v["debug_assertions"], cfg!(debug_assertions), "{v}");
}

/// A training config named like a reference policy is a training config: it
/// used to run the random policy and train nothing.
#[test]
fn a_config_file_named_random_json_trains_an_agent() {
    let d = temp_dir("named-random");
    let cfg = d.join("random.json");
    let o = bench(&["show", "best"]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(&cfg, &o.stdout).unwrap();
    let out = d.join("r");
    let o = bench(&[
        "run",
        "--agent",
        cfg.to_str().unwrap(),
        "--seeds",
        "0..1",
        "--episodes",
        "5",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rc = json(&out.join("config.json"));
    assert!(rc["reference"].is_null(), "{rc}");
    assert_eq!(rc["agent"], "random");
    let seed = json(&out.join("seeds/0.json"));
    assert!(seed["env_steps"].as_u64().unwrap() > 0, "nothing trained");
}

/// A file in the current folder never replaces a preset of the same name, and
/// a bare name that is both is refused with how to write either.
#[test]
fn presets_are_never_shadowed_by_files() {
    let d = temp_dir("shadow");
    std::fs::write(d.join("best"), "{\"episodes\": 3}").unwrap();
    let run_in = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_bench-suite"))
            .args(args)
            .current_dir(&d)
            .stdin(Stdio::null())
            .output()
            .unwrap()
    };
    let o = run_in(&["run", "--agent", "best", "--seeds", "0..1", "--out", "x"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.contains("both a preset name and a file") && e.contains("./best"),
        "{e}"
    );
    assert!(!d.join("x").exists());
    // the file, spelled as a path, is read as a config
    let o = run_in(&[
        "run", "--agent", "./best", "--seeds", "0..1", "--quiet", "--out", "y",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&d.join("y/config.json"))["config"]["episodes"], 3);
    // a file that is not a preset name, spelled bare, is not guessed either
    std::fs::write(d.join("mine"), "{}").unwrap();
    let o = run_in(&["run", "--agent", "mine", "--out", "z"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("./mine"), "{e}");
    assert!(!d.join("z").exists());
}

#[test]
fn a_reference_policy_gets_no_learning_curve_and_report_md_says_so() {
    let d = temp_dir("refcurve");
    let out = d.join("r");
    let o = bench(&[
        "run",
        "--agent",
        "follow",
        "--seeds",
        "0..1",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join("learning_curve.png").exists());
    assert!(!out.join("learning_curve.svg").exists());
    // its other figures are drawn, each as PNG and SVG
    for f in ["start_map.png", "start_map.svg"] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("No learning curve: follow is a reference policy"),
        "{report}"
    );
}
