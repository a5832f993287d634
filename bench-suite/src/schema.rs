//! JSON Schemas of the data formats, in `docs/schema/`, generated from the
//! Rust types with `schemars` (which reads their serde attributes). The
//! generator is test code: `schemas_in_docs_are_up_to_date` writes the files
//! when `PATHSEARCH_WRITE_SCHEMAS=1` is set and otherwise fails when they
//! differ from what the types give, so CI catches a format changed without its
//! schema.

#[cfg(test)]
mod tests {
    use crate::arm::{RunConfig, Scripted};
    use crate::results::tests::seed;
    use crate::results::{StartMap, Summary};
    use crate::train_worlds::TrainWorlds;
    use schemars::{schema_for, Schema};
    use serde::Serialize;
    use serde_json::Value;
    use std::io::BufRead;
    use std::path::{Path, PathBuf};

    const STALE: &str =
        "schema out of date: run PATHSEARCH_WRITE_SCHEMAS=1 cargo test -p bench-suite schema";

    /// The repository's `docs/schema/`.
    fn schema_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/schema")
    }

    /// Every schema, with its file name in `docs/schema/`.
    fn schemas() -> Vec<(&'static str, Schema)> {
        vec![
            ("testset.schema.json", schema_for!(worldgen::TestSet)),
            ("agent-config.schema.json", schema_for!(agent::Config)),
            ("run-config.schema.json", schema_for!(RunConfig)),
            (
                "seed-result.schema.json",
                schema_for!(crate::results::SeedResult),
            ),
            ("summary.schema.json", schema_for!(Summary)),
            (
                "explain.schema.json",
                schema_for!(crate::explain::Explanation),
            ),
        ]
    }

    /// A schema's file text: pretty JSON and a trailing newline.
    fn text(schema: &Schema) -> String {
        serde_json::to_string_pretty(schema).expect("a schema serialises") + "\n"
    }

    fn schema_named(name: &str) -> Value {
        let (_, s) = schemas()
            .into_iter()
            .find(|(n, _)| *n == name)
            .expect("a schema of that name");
        s.to_value()
    }

    #[test]
    fn schemas_in_docs_are_up_to_date() {
        let dir = schema_dir();
        let write = std::env::var("PATHSEARCH_WRITE_SCHEMAS").is_ok_and(|v| v == "1");
        if write {
            std::fs::create_dir_all(&dir).unwrap();
        }
        for (name, schema) in schemas() {
            let path = dir.join(name);
            let want = text(&schema);
            if write {
                crate::files::write_file(&path, want.as_bytes()).unwrap();
            } else {
                let have = std::fs::read_to_string(&path).unwrap_or_default();
                assert!(have == want, "{name}: {STALE}");
            }
        }
    }

    /// `json` (a serialised value of the schema's type) is an object whose keys
    /// are all among the schema's top-level `properties` and which holds every
    /// key the schema calls `required`.
    fn check(schema_name: &str, json: &Value, what: &str) {
        let schema = schema_named(schema_name);
        let props = schema["properties"]
            .as_object()
            .unwrap_or_else(|| panic!("{schema_name}: no top-level properties"));
        let obj = json
            .as_object()
            .unwrap_or_else(|| panic!("{what}: not a JSON object"));
        for key in obj.keys() {
            assert!(
                props.contains_key(key),
                "{what}: key {key:?} is not in {schema_name}"
            );
        }
        for key in schema["required"].as_array().into_iter().flatten() {
            let key = key.as_str().unwrap();
            assert!(
                obj.contains_key(key),
                "{what}: required key {key:?} of {schema_name} is missing"
            );
        }
    }

    fn check_value(schema_name: &str, value: &impl Serialize, what: &str) {
        check(schema_name, &serde_json::to_value(value).unwrap(), what);
    }

    /// The run folders committed under `bench-suite/runs/`, sorted.
    fn stored_runs() -> Vec<PathBuf> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("runs");
        let mut dirs: Vec<PathBuf> = walkdir::WalkDir::new(root)
            .into_iter()
            .filter_map(Result::ok)
            .filter(|e| e.file_name() == "config.json")
            .map(|e| e.path().parent().unwrap().to_path_buf())
            .collect();
        dirs.sort();
        assert!(!dirs.is_empty(), "no run folder under bench-suite/runs");
        dirs
    }

    fn read_json(path: &Path) -> Value {
        serde_json::from_slice(&std::fs::read(path).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    #[test]
    fn testset_schema_covers_the_standard_set() {
        let set = worldgen::TestSet::builtin(
            "standard",
            worldgen::testset::GeneratedSize::default(),
            &worldgen::WorldParams::default(),
        )
        .unwrap();
        check_value("testset.schema.json", &set, "the standard set");
    }

    #[test]
    fn agent_config_schema_covers_every_preset() {
        for name in agent::preset_names() {
            let config = agent::preset(name).unwrap();
            check_value("agent-config.schema.json", &config, name);
        }
    }

    /// Every config file of `bench-suite/configs` is a valid agent config
    /// (what `bench-suite run --agent FILE` reads) that the schema accepts.
    #[test]
    fn agent_config_schema_covers_every_checked_in_config_file() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        files.sort();
        assert!(files.len() > 10, "{} config files", files.len());
        for path in files {
            let value = read_json(&path);
            let config: agent::Config = serde_json::from_value(value.clone())
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            config
                .validate()
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            check(
                "agent-config.schema.json",
                &value,
                &path.display().to_string(),
            );
        }
    }

    #[test]
    fn run_config_schema_covers_made_and_stored_configs() {
        let rc = RunConfig {
            agent: "best".into(),
            config: agent::preset("best").unwrap(),
            train: TrainWorlds::Static,
            test_sets: vec![("standard".into(), "ab".repeat(32))],
            reference: Some(Scripted::Oracle),
        };
        check_value("run-config.schema.json", &rc, "a reference run's config");
        for dir in stored_runs() {
            let path = dir.join("config.json");
            check(
                "run-config.schema.json",
                &read_json(&path),
                &path.display().to_string(),
            );
        }
    }

    #[test]
    fn seed_result_schema_covers_made_and_stored_seed_files() {
        let mut r = seed(3, 0.5, Some(12.0));
        r.start_map = Some(StartMap::new(
            worldgen::testset::WorldSource::File("w.png".into()),
            4,
            2,
            [(glam::IVec2::new(1, 1), true)],
        ));
        check_value(
            "seed-result.schema.json",
            &r,
            "a seed result with a start map",
        );
        for dir in stored_runs() {
            let path = dir.join("seeds.jsonl.gz");
            let Ok(file) = std::fs::File::open(&path) else {
                continue;
            };
            let lines = std::io::BufReader::new(flate2::read::GzDecoder::new(file)).lines();
            let first = lines.map(Result::unwrap).next().expect("a seed line");
            let json: Value = serde_json::from_str(&first).unwrap();
            check(
                "seed-result.schema.json",
                &json,
                &path.display().to_string(),
            );
        }
    }

    #[test]
    fn summary_schema_covers_made_and_stored_summaries() {
        let s = Summary::new("x", &[seed(1, 1.0, Some(10.0)), seed(2, 0.0, None)]);
        check_value("summary.schema.json", &s, "a summary of two seeds");
        for dir in stored_runs() {
            let path = dir.join("summary.json");
            check(
                "summary.schema.json",
                &read_json(&path),
                &path.display().to_string(),
            );
        }
    }
}
