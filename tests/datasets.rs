//! The checked-in datasets are exactly what the generator makes.

use std::path::Path;

#[test]
fn checked_in_datasets_match_the_generator_byte_for_byte() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets");
    let files = worldgen::datasets::build();
    assert!(
        files.len() > 300,
        "expected hundreds of files, got {}",
        files.len()
    );
    for (rel, bytes) in files {
        let found = std::fs::read(dir.join(&rel)).unwrap_or_else(|e| {
            panic!("datasets/{rel}: {e}; run worldgen datasets --write datasets/")
        });
        assert!(found == bytes, "datasets/{rel} differs from the generator");
    }
}

#[test]
fn manifest_hashes_name_the_stored_files() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets");
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).unwrap()).unwrap();
    for entry in manifest["sets"]
        .as_array()
        .unwrap()
        .iter()
        .chain(manifest["worlds"].as_array().unwrap())
    {
        let file = entry["file"].as_str().unwrap();
        let bytes = std::fs::read(dir.join(file)).unwrap();
        assert_eq!(
            entry["sha256"].as_str().unwrap(),
            worldgen::sha256_hex(&bytes),
            "{file}"
        );
    }
    let standard = &manifest["sets"][0];
    assert_eq!(standard["name"], "standard");
    assert_eq!(standard["starts"], 33);
}
