//! `bench-suite compare` run as a user would, on run folders built here (a
//! config.json and one seed file per seed, the layout `bench-suite run` writes).

use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn bench(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bench-suite"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bench-suite-compare-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes a run folder of `agent` trained for `episodes`, with one seed per
/// score of each set (`sets[k].1[s]`: seed `s`'s final success on set `k`).
fn write_run(dir: &Path, agent: &str, episodes: u32, sets: &[(&str, &[f64])]) {
    std::fs::create_dir_all(dir.join("seeds")).unwrap();
    let test_sets: Vec<serde_json::Value> = sets
        .iter()
        .map(|(n, _)| serde_json::json!([n, format!("{:064x}", n.len())]))
        .collect();
    let config = serde_json::json!({
        "agent": agent,
        "config": {"episodes": episodes},
        "train": "static",
        "test_sets": test_sets,
    });
    std::fs::write(
        dir.join("config.json"),
        serde_json::to_string_pretty(&config).unwrap(),
    )
    .unwrap();
    for seed in 0..sets[0].1.len() {
        let finals: serde_json::Map<String, serde_json::Value> = sets
            .iter()
            .map(|(n, v)| {
                (
                    n.to_string(),
                    serde_json::json!({"success": v[seed], "steps_success": null, "steps_all": 100.0, "starts": 10}),
                )
            })
            .collect();
        let r = serde_json::json!({
            "seed": seed, "diverged": false, "diverged_at": null, "episodes": episodes,
            "env_steps": 1000, "learn_steps": 900, "wall_s": 1.0, "final_max_q": 0.5,
            "final_scores": finals, "curve": [],
            "train": {"block": 10, "success": [], "steps": [], "max_q": []},
            "example": null,
        });
        std::fs::write(
            dir.join("seeds").join(format!("{seed}.json")),
            serde_json::to_string(&r).unwrap(),
        )
        .unwrap();
    }
}

/// Two runs on the static world's four sets: `good` wins every task.
fn fixture(tag: &str) -> (PathBuf, PathBuf, PathBuf) {
    let d = temp_dir(tag);
    let (a, b) = (d.join("good"), d.join("poor"));
    write_run(
        &a,
        "good",
        1000,
        &[
            ("standard", &[0.9, 1.0, 0.8, 0.95]),
            ("corner", &[0.7, 0.9, 0.8, 0.6]),
            ("above", &[1.0, 1.0, 1.0, 0.9]),
            ("below", &[0.8, 0.85, 0.9, 0.7]),
        ],
    );
    write_run(
        &b,
        "poor",
        1000,
        &[
            ("standard", &[0.1, 0.3, 0.2]),
            ("corner", &[0.0, 0.1, 0.2]),
            ("above", &[0.5, 0.4, 0.3]),
            ("below", &[0.2, 0.1, 0.0]),
        ],
    );
    (d, a, b)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn compare_prints_the_tables_and_writes_every_file() {
    let (d, a, b) = fixture("files");
    let out = d.join("out");
    let o = bench(&["compare", s(&a), s(&b), "--out", s(&out)]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(text(&o.stderr), "", "no warning expected");
    let stdout = text(&o.stdout);
    assert!(stdout.contains("| agent | IQM [95% CI] | mean [95% CI] | median [95% CI] | optimality gap [95% CI] | runs x tasks |"), "{stdout}");
    assert!(stdout.contains("| good | "), "{stdout}");
    assert!(
        stdout.contains(" | 4 x 4 |") && stdout.contains(" | 3 x 4 |"),
        "{stdout}"
    );
    // good beats poor on every pair of seeds of every task
    assert!(
        stdout.contains("| good | – | 1.000 [1.000, 1.000] |"),
        "{stdout}"
    );
    assert!(
        stdout.contains("| poor | 0.000 [0.000, 0.000] | – |"),
        "{stdout}"
    );
    for f in [
        "compare.md",
        "compare.json",
        "compare.csv",
        "profiles.png",
        "profiles.svg",
        "poi.png",
        "poi.svg",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let poi = std::fs::read_to_string(out.join("poi.svg")).unwrap();
    assert!(
        // the SVG escapes ">"
        poi.contains("P(good &gt; poor) = 1.000 [1.000, 1.000]"),
        "{poi}"
    );
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(stdout.starts_with(&md), "compare.md is the printed report");
    let png = std::fs::read(out.join("profiles.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"));
    let svg = std::fs::read_to_string(out.join("profiles.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("good (4 runs x 4 tasks)"));

    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("compare.json")).unwrap()).unwrap();
    assert_eq!(
        j["sets"],
        serde_json::json!(["standard", "corner", "above", "below"])
    );
    assert_eq!(j["reps"], 2000);
    assert_eq!(j["seed"], 0);
    let sha = Sha256::digest(std::fs::read(a.join("config.json")).unwrap());
    let hex: String = sha.iter().map(|b| format!("{b:02x}")).collect();
    assert_eq!(j["inputs"][0]["config_sha256"], hex.as_str());
    assert_eq!(j["inputs"][0]["label"], "good");
    assert_eq!(
        j["inputs"][1]["scores"]["corner"],
        serde_json::json!([0.0, 0.1, 0.2])
    );
    // IQM of good: 16 scores, 4 cut from each end
    let mut all = vec![
        0.9, 1.0, 0.8, 0.95, 0.7, 0.9, 0.8, 0.6, 1.0, 1.0, 1.0, 0.9, 0.8, 0.85, 0.9, 0.7,
    ];
    all.sort_by(f64::total_cmp);
    let iqm = all[4..12].iter().sum::<f64>() / 8.0;
    let got = j["aggregates"][0]["iqm"]["estimate"].as_f64().unwrap();
    assert!((got - iqm).abs() < 1e-12, "{got} {iqm}");
    // the profile of poor at tau = 0: 10 of its 12 scores are above 0
    let f0 = j["profiles"][1]["fraction"][0].as_f64().unwrap();
    assert!((f0 - 10.0 / 12.0).abs() < 1e-12, "{f0}");

    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    // the success aggregates, the pair, the profiles and each set's own IQM
    // (no seed has steps)
    assert_eq!(rows.len(), 4 * 2 + 2 + 101 * 2 + 4 * 2);
    assert!(rows
        .iter()
        .any(|row| &row[0] == "probability_of_improvement"
            && &row[1] == "good"
            && &row[2] == "poor"
            && row[4].parse::<f64>() == Ok(1.0)));
}

#[test]
fn compare_output_is_the_same_bytes_twice() {
    let (d, a, b) = fixture("bytes");
    let (o1, o2) = (d.join("one"), d.join("two"));
    for out in [&o1, &o2] {
        let o = bench(&["compare", s(&a), s(&b), "--reps", "300", "--out", s(out)]);
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    for f in [
        "compare.md",
        "compare.json",
        "compare.csv",
        "profiles.png",
        "profiles.svg",
        "poi.png",
        "poi.svg",
    ] {
        assert_eq!(
            std::fs::read(o1.join(f)).unwrap(),
            std::fs::read(o2.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

#[test]
fn one_folder_gives_aggregates_without_poi() {
    let (d, a, _b) = fixture("one");
    let o = bench(&["compare", s(&a), "--reps", "200"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(stdout.contains("| good | ") && stdout.contains("needs at least two run folders"));
    assert!(!stdout.contains("P(row > column) |"));
    let out = d.join("out");
    let o = bench(&["compare", s(&a), "--reps", "200", "--out", s(&out)]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(out.join("profiles.png").is_file() && !out.join("poi.png").exists());
}

#[test]
fn other_episode_counts_warn_but_compare() {
    let (d, a, _b) = fixture("episodes");
    let short = d.join("short");
    write_run(
        &short,
        "short",
        100,
        &[
            ("standard", &[0.5, 0.4]),
            ("corner", &[0.1, 0.2]),
            ("above", &[0.3, 0.3]),
            ("below", &[0.1, 0.0]),
        ],
    );
    let o = bench(&["compare", s(&a), s(&short), "--reps", "200"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let e = text(&o.stderr);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.contains("warning") && e.contains("not comparable") && e.contains("100"),
        "{e}"
    );
}

#[test]
fn equal_agent_labels_get_their_folder_names() {
    let d = temp_dir("labels");
    let (a, b) = (d.join("first"), d.join("second"));
    write_run(&a, "best", 1000, &[("standard", &[0.5, 0.6])]);
    write_run(&b, "best", 1000, &[("standard", &[0.7, 0.6])]);
    let o = bench(&["compare", s(&a), s(&b), "--reps", "200"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains("| best (first) | ") && stdout.contains("| best (second) | "),
        "{stdout}"
    );
}

/// Bad input: non-zero exit, one line on stderr containing `needle`, nothing at `out`.
fn check_refused(args: &[&str], needle: &str, out: &Path) {
    let o = bench(args);
    assert!(!o.status.success(), "{args:?} succeeded");
    let e = text(&o.stderr);
    assert_eq!(e.lines().count(), 1, "{args:?}: not one line: {e}");
    assert!(e.contains(needle), "{args:?}: {e:?} lacks {needle:?}");
    assert!(!out.exists(), "{args:?} created {}", out.display());
    assert_eq!(text(&o.stdout), "", "{args:?} printed a table");
}

#[test]
fn compare_refuses_bad_input_with_one_line() {
    let (d, a, b) = fixture("errors");
    let out = d.join("out");
    let o = s(&out);
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    check_refused(
        &["compare", s(&a), s(&empty), "--out", o],
        "is not a bench-suite run folder (no config.json)",
        &out,
    );
    check_refused(
        &["compare", s(&a), s(&d.join("nowhere")), "--out", o],
        "is not a bench-suite run folder",
        &out,
    );
    for (goal, needle) in [
        ("0.9", "expected SUCCESS,STEPS"),
        ("1.5,2", "success 1.5 must be in [0, 1]"),
        (
            "0.9,-1",
            "must be a finite multiple of the oracle's above 0",
        ),
    ] {
        check_refused(
            &["compare", s(&a), "--goal", goal, "--out", o],
            needle,
            &out,
        );
    }
    let other = d.join("other-kind");
    write_run(&other, "multi", 1000, &[("multi-corner", &[0.5, 0.2])]);
    check_refused(
        &["compare", s(&a), s(&other), "--out", o],
        "share no test set",
        &out,
    );
    check_refused(
        &[
            "compare",
            s(&a),
            s(&other),
            "--sets",
            "standard",
            "--out",
            o,
        ],
        "test set 'standard' is not in",
        &out,
    );
    check_refused(
        &["compare", s(&a), s(&b), "--sets", "nope", "--out", o],
        "pick --sets from the sets every folder has: standard, corner, above, below",
        &out,
    );
    check_refused(
        &["compare", s(&a), s(&a), "--out", o],
        "is given twice",
        &out,
    );
    check_refused(
        &["compare", s(&a), s(&b), "--reps", "0", "--out", o],
        "'--reps <N>': must be at least 1",
        &out,
    );
    let no_seeds = d.join("no-seeds");
    write_run(&no_seeds, "x", 1000, &[("standard", &[0.5])]);
    std::fs::remove_file(no_seeds.join("seeds/0.json")).unwrap();
    check_refused(
        &["compare", s(&a), s(&no_seeds), "--out", o],
        "holds no finished seed",
        &out,
    );
    let holed = d.join("holed");
    write_run(
        &holed,
        "holed",
        1000,
        &[("standard", &[0.5, 0.6]), ("corner", &[0.1, 0.2])],
    );
    let seed1 = holed.join("seeds/1.json");
    let mut r: serde_json::Value = serde_json::from_slice(&std::fs::read(&seed1).unwrap()).unwrap();
    r["final_scores"].as_object_mut().unwrap().remove("corner");
    std::fs::write(&seed1, r.to_string()).unwrap();
    check_refused(
        &[
            "compare",
            s(&a),
            s(&holed),
            "--sets",
            "standard,corner",
            "--out",
            o,
        ],
        "seed 1 has no final score on 'corner'",
        &out,
    );
    check_refused(&["compare"], "required arguments", &out);
}

/// Gives every seed of the run folder `dir` checkpoints on `standard` at
/// episodes 500 and 1000 (success `0.5 * final` and `final`, the seed's
/// final score there), with environment steps when `steps`.
fn add_checkpoints(dir: &Path, steps: bool) {
    for f in std::fs::read_dir(dir.join("seeds")).unwrap() {
        let p = f.unwrap().path();
        let mut r: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
        let last = r["final_scores"]["standard"]["success"].as_f64().unwrap();
        let point = |e: u32, v: f64, s: u64| {
            let mut c = serde_json::json!({"episode": e, "sets": {"standard": {"success": v, "steps_success": null, "steps_all": 100.0, "starts": 10}}});
            if steps {
                c["env_steps"] = s.into();
            }
            c
        };
        r["curve"] = serde_json::json!([point(500, 0.5 * last, 400), point(1000, last, 1000)]);
        std::fs::write(&p, serde_json::to_string(&r).unwrap()).unwrap();
    }
}

#[test]
fn compare_draws_the_learning_curves_of_folders_with_checkpoints() {
    let (d, a, b) = fixture("curves");
    add_checkpoints(&a, true);
    add_checkpoints(&b, true);
    let compare = |out: &Path| {
        let o = bench(&[
            "compare",
            s(&a),
            s(&b),
            "--sets",
            "standard,corner",
            "--out",
            s(out),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        text(&o.stdout)
    };
    let out = d.join("out");
    let stdout = compare(&out);
    assert!(
        stdout.contains("poi.svg, curves-standard.png, curves-standard.svg to"),
        "{stdout}"
    );
    // the seeds have checkpoints on standard only
    assert!(!out.join("curves-corner.png").exists());
    let png = std::fs::read(out.join("curves-standard.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"));
    let svg = std::fs::read_to_string(out.join("curves-standard.svg")).unwrap();
    for needle in [
        "Learning curves on standard",
        "good (4 seeds)",
        "poor (3 seeds)",
        "environment steps trained (mean over seeds)",
    ] {
        assert!(svg.contains(needle), "no {needle:?} in the SVG");
    }
    // the same bytes again
    let again = d.join("again");
    compare(&again);
    for f in ["curves-standard.png", "curves-standard.svg"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f} differs"
        );
    }
    // a folder whose seeds did not record the steps puts both at episodes
    add_checkpoints(&b, false);
    let out2 = d.join("out2");
    compare(&out2);
    let svg = std::fs::read_to_string(out2.join("curves-standard.svg")).unwrap();
    assert!(svg.contains("episodes trained") && !svg.contains("environment steps"));
}

/// Sets the seeds of the run folder `dir` on `set`: the set's sha256 in its
/// config, and seed `k`'s steps of successful episodes `steps[k]`.
fn set_steps(dir: &Path, set: &str, sha: &str, steps: &[Option<f64>]) {
    let p = dir.join("config.json");
    let mut c: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    for t in c["test_sets"].as_array_mut().unwrap() {
        if t[0] == set {
            t[1] = sha.into();
        }
    }
    std::fs::write(&p, serde_json::to_string_pretty(&c).unwrap()).unwrap();
    for (k, st) in steps.iter().enumerate() {
        let p = dir.join("seeds").join(format!("{k}.json"));
        let mut r: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
        r["final_scores"][set]["steps_success"] = serde_json::json!(st);
        std::fs::write(&p, serde_json::to_string(&r).unwrap()).unwrap();
    }
}

#[test]
fn compare_gives_the_steps_against_the_oracle_of_a_built_in_set_and_draws_them() {
    use worldgen::testset::{GeneratedSize, TestSet};
    let (d, a, b) = fixture("steps");
    let corner = TestSet::builtin("corner", GeneratedSize::default(), &Default::default()).unwrap();
    let sha = worldgen::sha256_hex(corner.to_json().as_bytes());
    let oracle = corner
        .starts
        .iter()
        .map(|s| f64::from(s.distance))
        .sum::<f64>()
        / corner.starts.len() as f64;
    set_steps(
        &a,
        "corner",
        &sha,
        &[Some(20.0), Some(22.0), Some(24.0), Some(26.0)],
    );
    // poor's first seed has no success there
    set_steps(&b, "corner", &sha, &[None, Some(40.0), Some(44.0)]);
    // compare on corner and standard with `extra` arguments, into `out`
    let compare = |extra: &[&str], out: &Path| {
        let mut args = vec!["compare", s(&a), s(&b), "--sets", "corner,standard"];
        args.extend_from_slice(extra);
        args.extend(["--out", s(out)]);
        let o = bench(&args);
        assert!(o.status.success(), "{}", text(&o.stderr));
        text(&o.stdout)
    };
    let out = d.join("out");
    let stdout = compare(&[], &out);
    let expect = [
        format!("Steps of successful episodes on corner (oracle: {oracle:.1} steps"),
        format!("| 23.0 [21.0, 25.0] | {:.2} [", 23.0 / oracle),
        "| 42.0 [40.0, 44.0] |".to_string(),
        "| 2 |\n".to_string(),
        "| good - poor | -19.0 [".to_string(),
        // the other set's seeds have no steps and no known oracle
        "Steps of successful episodes on standard (oracle steps unknown for this set)".to_string(),
        "steps-corner.png, steps-corner.svg to".to_string(),
    ];
    for e in &expect {
        assert!(stdout.contains(e.as_str()), "no {e:?} in\n{stdout}");
    }
    assert!(
        !out.join("steps-standard.png").exists(),
        "no steps, no figure"
    );
    let png = std::fs::read(out.join("steps-corner.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"));
    let svg = std::fs::read_to_string(out.join("steps-corner.svg")).unwrap();
    for needle in [
        "Success against steps on corner",
        "good: steps ",
        "poor: steps ",
    ] {
        assert!(svg.contains(needle), "no {needle:?} in the SVG");
    }
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("compare.json")).unwrap()).unwrap();
    assert_eq!(j["steps"][0]["set"], "corner");
    assert_eq!(j["steps"][0]["oracle"].as_f64(), Some(oracle));
    assert_eq!(j["steps"][0]["inputs"][1]["seeds"], 2);
    assert_eq!(j["steps"][1]["oracle"], serde_json::Value::Null);
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert!(rows.iter().any(|row| &row[0] == "steps_difference"
        && &row[1] == "good"
        && &row[2] == "poor"
        && row[4].parse::<f64>() == Ok(-19.0)
        && &row[9] == "corner"));
    let ratio = rows
        .iter()
        .find(|row| &row[0] == "steps_per_oracle" && &row[1] == "good")
        .unwrap();
    assert_eq!(ratio[4].parse::<f64>().unwrap(), 23.0 / oracle);
    // a goal: checked in the tables, drawn as dashed lines
    let goal = d.join("goal");
    let stdout = compare(&["--goal", "0.75,1.5"], &goal);
    // good: IQM 0.75 on corner (its middle seeds 0.7 and 0.8), steps 23 well
    // within 1.5x of the set's oracle; poor: IQM 0.1
    assert!(
        23.0 / oracle < 1.5,
        "the fixture assumes a long oracle route: {oracle}"
    );
    let met = "met by good.";
    for e in [
        format!("Goal (success IQM at least 0.75 with steps at most 1.5x the oracle's; point estimates): {met}"),
        "not checked, the oracle steps of this set are unknown".to_string(),
    ] {
        assert!(stdout.contains(e.as_str()), "no {e:?} in\n{stdout}");
    }
    let svg = std::fs::read_to_string(goal.join("steps-corner.svg")).unwrap();
    assert!(svg.contains("dashed: the goal, success IQM at least 0.75 with steps at most 1.5x"));
    // without a goal the files are those of before
    assert!(!std::fs::read_to_string(out.join("steps-corner.svg"))
        .unwrap()
        .contains("dashed"));
}
