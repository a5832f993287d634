//! `bench-suite explain`, run as a user would, on short runs made here with
//! `run --checkpoints`.

use agent::{ActionHistory, Checkpoint, Evaluator, RelevanceMethod};
use bench_suite::train_worlds::TrainWorlds;
use glam::IVec2;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use worldgen::task::Env;
use worldgen::testset::{StartFilter, TestSet, WorldSource};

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
    let d = std::env::temp_dir().join(format!("bench-suite-explain-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A run folder made once per test process by `bench-suite run ARGS --out DIR`.
fn made_run(cell: &'static OnceLock<PathBuf>, tag: &str, args: &[&str]) -> &'static Path {
    cell.get_or_init(|| {
        let dir = temp_dir(tag).join("run");
        let mut all = vec!["run", "--seeds", "0..1", "--quiet", "--threads", "1"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--out", dir.to_str().unwrap()]);
        let o = bench(&all);
        assert!(o.status.success(), "{all:?}: {}", stderr(&o));
        dir
    })
}

/// `best` on Fig. 1, 20 episodes, with checkpoints (only the final one, 0-20).
fn static_run() -> &'static Path {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    made_run(&RUN, "static-run", &["--episodes", "20", "--checkpoints"])
}

/// `best` on fresh multi-corner worlds, 5 episodes, with checkpoints.
fn multi_corner_run() -> &'static Path {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    made_run(
        &RUN,
        "multi-corner-run",
        &[
            "--world",
            "multi-corner",
            "--episodes",
            "5",
            "--checkpoints",
        ],
    )
}

/// Bad input: exit code non-zero, one line on stderr containing `needle`, and
/// nothing created at `out`.
fn check_refused(args: &[&str], needle: &str, out: &Path) {
    let o = bench(args);
    assert!(!o.status.success(), "{args:?} succeeded");
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{args:?}: not one line: {e}");
    assert!(e.contains(needle), "{args:?}: {e:?} lacks {needle:?}");
    assert!(!out.exists(), "{args:?} created {}", out.display());
}

fn json(p: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

fn explain(run: &Path, out: &Path, extra: &[&str]) -> Value {
    let mut args = vec![
        "explain",
        run.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = bench(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    for f in ["explain.json", "explain.png", "explain.svg"] {
        assert!(out.join(f).is_file(), "{args:?}: no {f}");
    }
    json(&out.join("explain.json"))
}

fn f32s(v: &Value) -> Vec<f32> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect()
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Replays the episode of `e` with the library: the evaluator's batched
/// path on a one-start set (the same stream rule), the views from the task,
/// the memory from the actions, the relevances from `agent::relevance`;
/// every step of the JSON must agree.
fn check_against_replay(run: &Path, world: &worldgen::World, e: &Value, eval_epsilon: f32) {
    let ckpt = Checkpoint::from_bytes(
        &std::fs::read(run.join(e["checkpoint"].as_str().unwrap())).unwrap(),
    )
    .unwrap();
    let start = IVec2::new(
        e["start"][0].as_i64().unwrap() as i32,
        e["start"][1].as_i64().unwrap() as i32,
    );
    let mut set = TestSet::from_worlds(
        "one",
        "one start",
        vec![(WorldSource::File("w".into()), world.clone())],
        StartFilter::Any,
        None,
    )
    .unwrap();
    set.starts.retain(|s| s.point() == start);
    assert_eq!(set.starts.len(), 1);
    let ev = Evaluator::new(&set, std::slice::from_ref(world), &ckpt.config)
        .unwrap()
        .run(&ckpt.network, eval_epsilon, ckpt.seed)
        .unwrap();
    let ep = &ev.episodes[0];
    let steps = e["steps"].as_array().unwrap();
    assert_eq!(steps.len(), ep.steps as usize);
    let method: RelevanceMethod = e["method"].as_str().unwrap().parse().unwrap();
    let lrp_eps = e["lrp_epsilon"].as_f64().unwrap_or(0.01);
    let mut env = Env::new(world, ckpt.config.env).unwrap();
    let mut history = ActionHistory::for_config(&ckpt.config);
    history.reset();
    for (t, s) in steps.iter().enumerate() {
        let (x, y) = ep.path[t];
        assert_eq!(s["position"], serde_json::json!([x, y]), "step {t}");
        let action = ep.actions[t];
        assert_eq!(
            s["action"],
            bench_suite::explain::action_name(action),
            "step {t}"
        );
        assert_eq!(f32s(&s["q"]), ep.q_values[t].to_vec(), "step {t}");
        let mut input = env.reset(IVec2::new(x, y)).unwrap().to_vec();
        input.extend_from_slice(history.features());
        assert_eq!(f32s(&s["input"]), input, "step {t}");
        let a = action.index();
        let r = if e["contrast"] == true {
            let b = bench_suite::explain::best_other(&ep.q_values[t], a);
            let name = bench_suite::explain::action_name(worldgen::task::Action::from_index(b));
            assert_eq!(s["versus"], name, "step {t}");
            agent::relevance_contrast(&ckpt.network, &input, a, b, method, lrp_eps).unwrap()
        } else {
            assert_eq!(s.get("versus"), None, "step {t}");
            agent::relevance(&ckpt.network, &input, a, method, lrp_eps).unwrap()
        };
        assert_eq!(f64s(&s["relevance"]), r.scores, "step {t}");
        assert_eq!(
            s["q_explained"].as_f64().unwrap(),
            r.explained(),
            "step {t}"
        );
        history.push(action);
    }
    let end = ep.path.last().unwrap();
    assert_eq!(e["end"], serde_json::json!([end.0, end.1]));
    let outcome = serde_json::to_value(ep.outcome).unwrap();
    assert_eq!(e["outcome"], outcome);
}

/// The PNG decodes, with the size the SVG declares.
fn png_size(out: &Path) -> (u32, u32) {
    let img = image::open(out.join("explain.png")).unwrap();
    let svg = std::fs::read_to_string(out.join("explain.svg")).unwrap();
    let (w, h) = (img.width(), img.height());
    assert!(
        svg.contains(&format!("width=\"{w}\"")) && svg.contains(&format!("height=\"{h}\"")),
        "the SVG is not {w} x {h}"
    );
    (w, h)
}

#[test]
fn explain_draws_a_greedy_episode_that_replaying_the_policy_gives() {
    let run = static_run();
    let d = temp_dir("greedy");
    let out = d.join("out");
    let e = explain(run, &out, &["--start", "15,44", "--steps", "3"]);
    assert_eq!(e["checkpoint"], "checkpoints/0-20.ckpt");
    assert_eq!(
        (e["seed"].as_u64(), e["episode"].as_u64()),
        (Some(0), Some(20))
    );
    assert_eq!(e["method"], "grad-input");
    assert_eq!(e["lrp_epsilon"], Value::Null);
    assert_eq!(e["view"], 7);
    assert_eq!(e["history_features"], 16);
    assert_eq!(e["steps"][0]["input"].as_array().unwrap().len(), 65);
    let world = worldgen::WorldSpec::static_world().generate();
    assert_eq!(e["world_sha256"], world.sha256());
    check_against_replay(run, &world, &e, 0.0);
    for s in e["steps"].as_array().unwrap() {
        assert_eq!(s["greedy"], true);
        // gradient x input leaves out the biases' share only
        let sum = s["relevance_sum"].as_f64().unwrap();
        assert!(sum.is_finite());
        let q = s["q_explained"].as_f64().unwrap();
        let a = ["up", "down", "left", "right"]
            .iter()
            .position(|a| s["action"] == *a)
            .unwrap();
        assert!((q - s["q"][a].as_f64().unwrap()).abs() < 1e-5);
    }
    // one more step drawn widens the figure by a column
    let (w3, h3) = png_size(&out);
    let out4 = d.join("out4");
    explain(run, &out4, &["--start", "15,44", "--steps", "4"]);
    let (w4, h4) = png_size(&out4);
    assert_eq!((w4 - w3, h4), (bench_suite::explain_plot::COLUMN_WIDTH, h3));
    assert!(h3 >= 400, "{w3} x {h3}");
}

#[test]
fn explain_with_exploration_and_lrp_follows_the_evaluators_stream() {
    let run = static_run();
    let out = temp_dir("explore").join("out");
    let e = explain(
        run,
        &out,
        &[
            "--start",
            "15,44",
            "--eval-epsilon",
            "0.5",
            "--method",
            "lrp-epsilon",
            "--lrp-epsilon",
            "0.05",
        ],
    );
    assert_eq!(e["method"], "lrp-epsilon");
    assert_eq!(e["lrp_epsilon"], 0.05);
    let world = worldgen::WorldSpec::static_world().generate();
    check_against_replay(run, &world, &e, 0.5);
    let steps = e["steps"].as_array().unwrap();
    assert!(
        steps.iter().any(|s| s["greedy"] == false),
        "epsilon 0.5 explored no step in {} steps",
        steps.len()
    );
}

#[test]
fn a_contrast_explains_the_choice_against_the_best_other_action() {
    let run = static_run();
    let out = temp_dir("contrast").join("out");
    let e = explain(
        run,
        &out,
        &["--start", "15,44", "--contrast", "--steps", "2"],
    );
    assert_eq!(e["contrast"], true);
    let world = worldgen::WorldSpec::static_world().generate();
    check_against_replay(run, &world, &e, 0.0);
    // greedy: the action taken is the best, so the contrast is >= 0
    for s in e["steps"].as_array().unwrap() {
        assert!(s["q_explained"].as_f64().unwrap() >= 0.0, "{s}");
    }
}

#[test]
fn explain_plays_a_held_out_world_of_a_random_world_run() {
    let run = multi_corner_run();
    let train = TrainWorlds::Fresh {
        kind: worldgen::Kind::MultiCorner,
        any_angle: false,
    };
    let (world, name) = bench_suite::explain::pick_world(&train, Some("2"), 0).unwrap();
    assert_eq!(name, "held-out set multi-corner, world 2");
    let start = worldgen::valid_starts(&world, 7)[0];
    let out = temp_dir("heldout").join("out");
    let e = explain(
        run,
        &out,
        &[
            "--world",
            "2",
            "--start",
            &format!("{},{}", start.x, start.y),
        ],
    );
    assert_eq!(e["world"], name);
    assert_eq!(e["world_sha256"], world.sha256());
    check_against_replay(run, &world, &e, 0.0);
}

#[test]
fn bad_explain_requests_are_refused_with_one_line_and_no_files() {
    let run = static_run();
    let r = run.to_str().unwrap();
    let d = temp_dir("bad");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let check = |extra: &[&str], needle: &str| {
        let mut args = vec!["explain", r, "--out", o];
        args.extend_from_slice(extra);
        check_refused(&args, needle, &out);
    };
    check(&["--start", "15"], "is not X,Y");
    check(&["--start", "a,b"], "is not X,Y");
    check(&[], "--start");
    check(&["--start", "70,10"], "is off the 70 x 70 map");
    check(&["--start", "-1,10"], "is off the 70 x 70 map");
    check(&["--start", "0,0"], "is not a valid start");
    check(&["--start", "15,37"], "is not a valid start");
    check(
        &["--start", "15,44", "--seed", "3"],
        "no checkpoint of seed 3",
    );
    check(
        &["--start", "15,44", "--episode", "7"],
        "checkpoints at episodes 20 only",
    );
    check(&["--start", "15,44", "--world", "3"], "leave out --world");
    check(
        &["--start", "15,44", "--method", "lrp"],
        "unknown relevance method",
    );
    check(
        &["--start", "15,44", "--lrp-epsilon", "0"],
        "not a positive number",
    );
    check(
        &["--start", "15,44", "--eval-epsilon", "2"],
        "not a probability",
    );
    check(&["--start", "15,44", "--steps", "0"], "1..=64");
    check(
        &["--start", "15,44", "--first", "100000"],
        "the episode has",
    );
    let missing = d.join("missing");
    check_refused(
        &[
            "explain",
            missing.to_str().unwrap(),
            "--start",
            "15,44",
            "--out",
            o,
        ],
        "no such run folder",
        &out,
    );
    // a folder that is not a run folder
    check_refused(
        &[
            "explain",
            d.to_str().unwrap(),
            "--start",
            "15,44",
            "--out",
            o,
        ],
        "not a run folder",
        &out,
    );
    // a random-world run needs --world, and the index must exist
    let m = multi_corner_run().to_str().unwrap();
    check_refused(
        &["explain", m, "--start", "15,44", "--out", o],
        "pass --world I",
        &out,
    );
    check_refused(
        &[
            "explain", m, "--world", "100000", "--start", "15,44", "--out", o,
        ],
        "has worlds 0..",
        &out,
    );
}

#[test]
fn runs_without_checkpoints_or_network_are_refused_with_what_to_do() {
    let d = temp_dir("kinds");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    for (tag, args, needle) in [
        ("plain", vec!["--episodes", "5"], "--checkpoints"),
        (
            "drqn",
            vec!["--agent", "drqn", "--episodes", "5", "--checkpoints"],
            "recurrent",
        ),
        (
            "follow",
            vec!["--agent", "follow"],
            "reference policy follow",
        ),
    ] {
        let run = d.join(tag);
        let mut all = vec!["run", "--seeds", "0..1", "--quiet", "--threads", "1"];
        all.extend_from_slice(&args);
        all.extend_from_slice(&["--out", run.to_str().unwrap()]);
        let r = bench(&all);
        assert!(r.status.success(), "{all:?}: {}", stderr(&r));
        let args = [
            "explain",
            run.to_str().unwrap(),
            "--start",
            "15,44",
            "--out",
            o,
        ];
        check_refused(&args, needle, &out);
    }
}
