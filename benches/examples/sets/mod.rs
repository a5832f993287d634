//! The checked-in held-out sets the examples read (`datasets/sets`).

use std::path::Path;
use worldgen::{TestSet, World};

/// The checked-in set `name` and its worlds, or a one-line error that names
/// the set and what to give instead.
pub fn read_set(name: &str) -> Result<(TestSet, Vec<World>), String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets/sets");
    let set = TestSet::read(&dir.join(format!("{name}.json"))).map_err(|e| {
        format!("set {name}: {e} (name a checked-in set of datasets/sets, such as multi-corner or one-corner)")
    })?;
    let worlds = set
        .load_worlds(&dir)
        .map_err(|e| format!("set {name}: {e}"))?;
    Ok((set, worlds))
}
