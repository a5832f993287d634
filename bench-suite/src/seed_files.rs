//! The seed results of a run folder on disk: one `seeds/SEED.json` each, or
//! packed into one `seeds.jsonl.gz`.

use crate::results::SeedResult;
use anyhow::{bail, Context, Result};
use std::path::Path;

/// The packed seed results of a run folder: one compact JSON line per seed, in
/// seed order, gzip-compressed (see [`pack_seeds`]).
pub const PACKED: &str = "seeds.jsonl.gz";

/// The folder of a run's seed files, one `SEED.json` each.
pub const SEEDS_DIR: &str = "seeds";

/// True when `dir` holds packed seed results (`seeds.jsonl.gz`).
pub fn is_packed(dir: &Path) -> bool {
    dir.join(PACKED).is_file()
}

/// Reads the seed results of a run folder, sorted by seed: the files
/// `seeds/*.json`, or the packed `seeds.jsonl.gz`. A folder holding both is
/// refused unless they hold identical results.
pub fn read_seeds(dir: &Path) -> Result<Vec<SeedResult>> {
    let loose = dir.join(SEEDS_DIR).is_dir();
    match (loose, is_packed(dir)) {
        (true, false) => read_loose_seeds(dir),
        (false, true) => read_packed_seeds(dir),
        (true, true) => {
            let (a, b) = (read_loose_seeds(dir)?, read_packed_seeds(dir)?);
            if a != b {
                bail!(
                    "{} holds both seeds/ and {PACKED} with different results; keep one (`bench-suite unpack` restores seeds/ from the packed file, `bench-suite pack` packs seeds/)",
                    dir.display()
                );
            }
            Ok(a)
        }
        (false, false) => bail!(
            "{} holds neither seeds/ nor {PACKED}; is it a bench-suite run folder?",
            dir.display()
        ),
    }
}

/// Reads every `seeds/*.json` of a run folder, sorted by seed.
pub fn read_loose_seeds(dir: &Path) -> Result<Vec<SeedResult>> {
    let seeds_dir = dir.join(SEEDS_DIR);
    let mut out = Vec::new();
    let entries = std::fs::read_dir(&seeds_dir)
        .with_context(|| format!("cannot read {}", seeds_dir.display()))?;
    for e in entries {
        let p = e?.path();
        if p.extension().is_some_and(|x| x == "json") {
            let text = std::fs::read_to_string(&p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            let r: SeedResult = serde_json::from_str(&text)
                .with_context(|| format!("{} is not a seed result", p.display()))?;
            out.push(r);
        }
    }
    out.sort_by_key(|r| r.seed);
    Ok(out)
}

/// Reads the packed `seeds.jsonl.gz` of a run folder; its seeds must be
/// distinct and in ascending order, as [`pack_seeds`] writes them.
pub fn read_packed_seeds(dir: &Path) -> Result<Vec<SeedResult>> {
    use std::io::BufRead;
    let p = dir.join(PACKED);
    let file = std::fs::File::open(&p).with_context(|| format!("cannot read {}", p.display()))?;
    let reader = std::io::BufReader::new(flate2::read::MultiGzDecoder::new(file));
    let mut out: Vec<SeedResult> = Vec::new();
    for (i, line) in reader.lines().enumerate() {
        let line = line.with_context(|| format!("{} is not a gzip file of text", p.display()))?;
        if line.trim().is_empty() {
            continue;
        }
        let r: SeedResult = serde_json::from_str(&line)
            .with_context(|| format!("{} line {} is not a seed result", p.display(), i + 1))?;
        if out.last().is_some_and(|l| l.seed >= r.seed) {
            bail!(
                "{} line {}: seed {} is out of order or repeated; seeds are packed in ascending order",
                p.display(),
                i + 1,
                r.seed
            );
        }
        out.push(r);
    }
    Ok(out)
}

/// The bytes of a packed `seeds.jsonl.gz`: one compact JSON line per result
/// (serde_json's shortest round-trip floats), in the order given, gzip at the
/// default level with a fixed header (no file name, modification time 0,
/// operating system "unknown"), so the same results always give the same bytes.
pub fn pack_seeds(results: &[SeedResult]) -> Result<Vec<u8>> {
    use std::io::Write;
    let mut text = Vec::new();
    for r in results {
        serde_json::to_writer(&mut text, r).context("serialising a seed result")?;
        text.push(b'\n');
    }
    let mut gz = flate2::GzBuilder::new()
        .mtime(0)
        .operating_system(255)
        .write(Vec::new(), flate2::Compression::default());
    gz.write_all(&text).context("compressing")?;
    gz.finish().context("compressing")
}

/// The bytes of one seed file `seeds/SEED.json`, as a run writes it.
pub fn seed_file_bytes(r: &SeedResult) -> Result<Vec<u8>> {
    Ok((serde_json::to_string_pretty(r).context("serialising")? + "\n").into_bytes())
}

/// The seeds a run folder holds (seed files or packed).
pub fn seeds_present(dir: &Path) -> Result<std::collections::BTreeSet<u64>> {
    if !dir.join(SEEDS_DIR).is_dir() && !is_packed(dir) {
        return Ok(Default::default());
    }
    Ok(read_seeds(dir)?.into_iter().map(|r| r.seed).collect())
}
