//! Learning curves against environment steps, from the real binary.

use std::path::PathBuf;
use std::process::{Command, Stdio};

fn json(p: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

#[test]
fn every_checkpoint_records_the_environment_steps_trained_and_the_run_draws_them() {
    let d: PathBuf =
        std::env::temp_dir().join(format!("bench-suite-curves-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let config = d.join("short-checkpoints.json");
    std::fs::create_dir_all(&d).unwrap();
    let mut c: serde_json::Value = serde_json::from_slice(
        &Command::new(env!("CARGO_BIN_EXE_bench-suite"))
            .args(["show", "best"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    c["checkpoint_every"] = 5.into();
    c["episodes"] = 17.into();
    std::fs::write(&config, c.to_string()).unwrap();
    let out = d.join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_bench-suite"))
        .args([
            "run",
            "--agent",
            config.to_str().unwrap(),
            "--seeds",
            "0..2",
            "-q",
        ])
        .arg("--out")
        .arg(&out)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for seed in 0..2 {
        let r = json(&out.join(format!("seeds/{seed}.json")));
        let curve = r["curve"].as_array().unwrap();
        let episodes: Vec<u64> = curve
            .iter()
            .map(|p| p["episode"].as_u64().unwrap())
            .collect();
        assert_eq!(episodes, [5, 10, 15, 17]);
        let steps: Vec<u64> = curve
            .iter()
            .map(|p| p["env_steps"].as_u64().unwrap())
            .collect();
        // increasing (every episode takes at least one step), ending at the run's total
        assert!(steps.windows(2).all(|w| w[0] + 2 <= w[1]), "{steps:?}");
        assert!(steps[0] >= 5, "{steps:?}");
        assert_eq!(steps[3], r["env_steps"].as_u64().unwrap());
    }
    let summary = json(&out.join("summary.json"));
    let point = summary["curve"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["episode"] == 17 && p["set"] == "standard")
        .unwrap()
        .clone();
    let want: f64 = (0..2)
        .map(|s| {
            json(&out.join(format!("seeds/{s}.json")))["env_steps"]
                .as_f64()
                .unwrap()
        })
        .sum::<f64>()
        / 2.0;
    assert_eq!(point["env_steps_mean"].as_f64().unwrap(), want);
    let png = std::fs::read(out.join("learning_curve_env_steps.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(out.join("learning_curve_env_steps.svg").is_file());
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("learning_curve_env_steps.png"), "{report}");
}
