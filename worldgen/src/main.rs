//! `worldgen`: generate, check and list path-search worlds and test sets.
//!
//! A thin binary: `main` maps errors to exit codes (0 success, 1 runtime
//! failure, 2 usage error); `run` does the work through the library.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use worldgen::testset::{GeneratedSize, MAX_SET_WORLDS, MAX_STARTS_PER_WORLD};
use worldgen::{
    parse_size, CornerRange, Generator, Kind, Layout, TargetShape, TestSet, World, WorldParams,
    WorldSpec,
};

const EXAMPLES: &str = "\
Examples:
  worldgen --kind multi-corner --seed 7 > world.png
  worldgen --kind one-corner --seed 3 --format ascii
  worldgen --kind rotated --seed 5 --any-angle -o rotated.png
  worldgen --kind multi-corner --seed 1 --corners 4..8 --size 100x80 --format json
  worldgen --kind multi-corner --generator code --seed 3 --format ascii
  worldgen --kind static --target line --format ascii
  worldgen testset standard > standard.json
  worldgen testset multi-corner --worlds 100 --starts 10 > multi.json
  worldgen check my-world.png
  worldgen datasets --check datasets/

Exit status: 0 success; 1 runtime failure (a file that cannot be read, is too
large, or is not a valid world or test set; a failed write); 2 usage error (bad
arguments or parameters). Every error is one line on stderr. A closed output
pipe (worldgen testset standard | head) ends quietly with status 0.";

/// Seeded path-search worlds (70 x 70 grayscale PNG: black background, one gray
/// path, white target pixels), their test sets, and a checker for worlds you draw.
#[derive(Parser, Debug)]
#[command(name = "worldgen", version, after_help = EXAMPLES, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    generate: GenerateArgs,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Build a test set (JSON) of (world, start) pairs.
    #[command(
        after_help = "Examples:\n  worldgen testset standard > standard.json\n  worldgen testset multi-corner --worlds 100 --starts 10 --corners 2..6 -o multi.json\n\nHeld-out worlds use seeds 2^63 + FIRST + i (training seeds are below 2^63);\nFIRST + WORLDS must be at most 2^63.\n\nExit status: 0 success; 1 runtime failure; 2 usage error."
    )]
    Testset(TestsetArgs),
    /// Validate a world PNG or a test set JSON and say what is wrong with it.
    #[command(
        after_help = "Examples:\n  worldgen check my-world.png --size 70x70\n  worldgen check datasets/sets/multi-corner.json\n  worldgen --kind static | worldgen check -\n\nExit status: 0 valid; 1 not valid (or unreadable); 2 usage error."
    )]
    Check(CheckArgs),
    /// Write or check the checked-in datasets folder.
    #[command(
        after_help = "Examples:\n  worldgen datasets --check datasets/\n  worldgen datasets --write datasets/\n\nExit status: 0 success; 1 a difference or a failed write; 2 usage error."
    )]
    Datasets(DatasetsArgs),
}

#[derive(Args, Debug)]
struct GenerateArgs {
    /// Kind of world: static, one-corner, rotated, multi-corner.
    #[arg(long, value_name = "KIND")]
    kind: Option<String>,
    /// Seed (unsigned 64-bit integer); the same seed gives the same bytes.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = parse_u64)]
    seed: u64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Png)]
    format: Format,
    /// World size WxH in pixels (one-corner and multi-corner only).
    #[arg(long, value_name = "WxH")]
    size: Option<String>,
    /// Corner count range MIN..MAX, both included (multi-corner only; default 2..6).
    #[arg(long, value_name = "MIN..MAX")]
    corners: Option<String>,
    /// Turn the static world by a seeded angle in [0, 360) degrees (rotated only).
    #[arg(long)]
    any_angle: bool,
    /// Target shape: plus (5 pixels, the code's filled circle of radius 1; the
    /// default) or line (3 pixels along the path).
    #[arg(long, value_name = "SHAPE", default_value = "plus")]
    target: String,
    /// multi-corner only: ours (default) or code (the authors' PathGenerator:
    /// 3..5 segments, nodes in [15, 55]^2 on 70x70; takes no --corners).
    #[arg(long, value_name = "NAME", default_value = "ours")]
    generator: String,
    /// Write to FILE (atomically) instead of standard output.
    #[arg(short = 'o', long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// PNG only: enlarge each pixel to an NxN block, for viewing (1..=32; a
    /// scaled image is a picture, not a world).
    #[arg(long, value_name = "N", default_value_t = 1, allow_negative_numbers = true, value_parser = parse_scale)]
    scale: u32,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Format {
    /// 8-bit grayscale PNG.
    Png,
    /// One text line per row: `.` background, `#` path, `T` target.
    Ascii,
    /// Spec, hash, corners and the ASCII rows as JSON.
    Json,
}

#[derive(Args, Debug)]
struct TestsetArgs {
    /// Set: standard, corner, above, below, one-corner, rotated, rotated-any-angle,
    /// multi-corner, multi-corner-code (or leave out and give --from-dir).
    #[arg(required_unless_present = "from_dir")]
    name: Option<String>,
    /// Build a set from every PNG world in DIR (each validated; every bad file is
    /// named). Starts: up to --starts per world whose route passes a corner (all
    /// valid starts with --any-start).
    #[arg(long, value_name = "DIR", conflicts_with = "name")]
    from_dir: Option<PathBuf>,
    /// With --from-dir: keep any valid start, not only those whose route passes a corner.
    #[arg(long, requires = "from_dir")]
    any_start: bool,
    /// Generated sets: number of held-out worlds (1..=10000).
    #[arg(long, default_value_t = 100, allow_negative_numbers = true, value_parser = parse_worlds)]
    worlds: u32,
    /// Generated sets: starts per world (1..=10000; each needing at least one corner).
    #[arg(long, default_value_t = 10, allow_negative_numbers = true, value_parser = parse_starts)]
    starts: u32,
    /// Generated sets: offset of the first seed within the test range (seeds
    /// 2^63 + FIRST + i; FIRST + WORLDS at most 2^63).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = parse_u64)]
    first: u64,
    /// Generated sets: world size WxH.
    #[arg(long, value_name = "WxH")]
    size: Option<String>,
    /// multi-corner set: corner range MIN..MAX.
    #[arg(long, value_name = "MIN..MAX")]
    corners: Option<String>,
    /// The set's name in the file, which names it in every table (default:
    /// the built-in set's name, or the folder's for --from-dir; 1..=200
    /// characters). Give validation worlds (--first) a name of their own.
    #[arg(long = "name", value_name = "NAME")]
    set_name: Option<String>,
    /// Write to FILE (atomically) instead of standard output.
    #[arg(short = 'o', long, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct CheckArgs {
    /// The PNG world or test set JSON to check (`-`: standard input).
    file: PathBuf,
    /// PNG worlds: expected size WxH (default 70x70).
    #[arg(long, value_name = "WxH", default_value = "70x70")]
    size: String,
}

#[derive(Args, Debug)]
struct DatasetsArgs {
    /// Regenerate in memory and fail on any byte difference with DIR.
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with = "write",
        required_unless_present = "write"
    )]
    check: Option<PathBuf>,
    /// (Re)write DIR from the generator.
    #[arg(long, value_name = "DIR")]
    write: Option<PathBuf>,
}

/// A usage error (bad arguments or parameters): exit code 2. Every other error
/// is a runtime failure: exit code 1.
#[derive(Debug)]
struct Usage(String);
impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for Usage {}

/// Marks `e` as a usage error.
fn usage(e: impl std::fmt::Display) -> anyhow::Error {
    Usage(e.to_string()).into()
}

/// A whole number >= 0 (a clear message for `-1`, which clap would call an
/// unexpected argument).
fn parse_u64(s: &str) -> Result<u64, String> {
    if s.trim_start().starts_with('-') {
        return Err("the value must be a whole number >= 0".into());
    }
    s.parse::<u64>()
        .map_err(|e| format!("{e}; give a whole number in 0..={}", u64::MAX))
}

/// A whole number in `lo..=hi`.
fn parse_in(s: &str, lo: u32, hi: u32) -> Result<u32, String> {
    let range = || format!("the value must be a whole number, at least {lo} and at most {hi}");
    if s.trim_start().starts_with('-') {
        return Err(range());
    }
    match s.parse::<u64>() {
        Ok(n) if (lo as u64..=hi as u64).contains(&n) => Ok(n as u32),
        Ok(_) => Err(range()),
        Err(e) => Err(format!("{e}; {}", range())),
    }
}

fn parse_scale(s: &str) -> Result<u32, String> {
    parse_in(s, 1, 32)
}

fn parse_worlds(s: &str) -> Result<u32, String> {
    parse_in(s, 1, MAX_SET_WORLDS as u32)
}

fn parse_starts(s: &str) -> Result<u32, String> {
    parse_in(s, 1, MAX_STARTS_PER_WORLD as u32)
}

fn main() -> ExitCode {
    let say_quietly = |text: &str| {
        let _ = say(text);
    };
    let cli: Cli =
        match pathsearch_cli::parse_args("worldgen", &say_quietly, &worldgen::fsutil::one_line) {
            Ok(cli) => cli,
            Err(status) => return status,
        };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let msg: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            eprintln!("worldgen: {}", worldgen::fsutil::one_line(&msg.join(": ")));
            ExitCode::from(if e.is::<Usage>() { 2 } else { 1 })
        }
    }
}

/// Writes `text` to standard output; a closed pipe is not an error (the
/// reader has what it wanted), so it is a quiet success.
fn say(text: &str) -> Result<()> {
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    match lock.write_all(text.as_bytes()).and_then(|_| lock.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(e).context("writing to standard output")
        }
        _ => Ok(()),
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None => generate(cli.generate),
        Some(Command::Testset(a)) => testset(a),
        Some(Command::Check(a)) => check(a),
        Some(Command::Datasets(a)) => datasets(a),
    }
}

fn params(size: Option<&str>, corners: Option<&str>, any_angle: bool) -> Result<WorldParams> {
    let mut p = WorldParams {
        any_angle,
        ..WorldParams::default()
    };
    if let Some(s) = size {
        p.size = parse_size(s).map_err(usage)?;
    }
    if let Some(c) = corners {
        p.corners = Some(c.parse::<CornerRange>().map_err(usage)?);
    }
    Ok(p)
}

fn generate(a: GenerateArgs) -> Result<()> {
    let Some(kind) = a.kind.as_deref() else {
        return Err(usage("no --kind given; try worldgen --kind multi-corner --seed 7 > world.png (see worldgen --help)"));
    };
    // `rotated-any-angle`, as bench-suite and the test sets name it, is
    // `rotated --any-angle`
    let (kind, any_angle) = match kind {
        "rotated-any-angle" => ("rotated", true),
        k => (k, a.any_angle),
    };
    let kind: Kind = kind.parse().map_err(usage)?;
    let mut p = params(a.size.as_deref(), a.corners.as_deref(), any_angle)?;
    p.target = a.target.parse::<TargetShape>().map_err(usage)?;
    p.generator = a.generator.parse::<Generator>().map_err(usage)?;
    let spec = WorldSpec::new(kind, a.seed, &p).map_err(usage)?;
    let world = spec.generate();
    let bytes = match a.format {
        Format::Png if a.scale > 1 => scaled_png(&world, a.scale),
        Format::Png => world.to_png(),
        Format::Ascii => world.to_ascii().into_bytes(),
        Format::Json => world_json(&spec, &world).into_bytes(),
    };
    emit(&bytes, a.output.as_deref(), matches!(a.format, Format::Png))
}

fn scaled_png(world: &World, scale: u32) -> Vec<u8> {
    let img = image::GrayImage::from_fn(world.width() * scale, world.height() * scale, |x, y| {
        let p = glam::IVec2::new((x / scale) as i32, (y / scale) as i32);
        image::Luma([world.level(p)])
    });
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .expect("encoding a PNG into memory cannot fail");
    out.into_inner()
}

fn world_json(spec: &WorldSpec, world: &World) -> String {
    let layout = Layout::from_world(world).expect("generated worlds are lines");
    let rows: Vec<String> = world.to_ascii().lines().map(str::to_string).collect();
    let v = serde_json::json!({
        "spec": spec,
        "sha256": world.sha256(),
        "width": world.width(),
        "height": world.height(),
        "path_len": layout.chain.len(),
        "corners": layout.corners.iter().map(|&i| [layout.chain[i].x, layout.chain[i].y]).collect::<Vec<_>>(),
        "targets": world.targets().iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
        "rows": rows,
    });
    serde_json::to_string_pretty(&v).expect("json serialises") + "\n"
}

/// Writes `bytes` to `out` atomically, or to standard output (refusing binary
/// data on a terminal; a closed pipe is a quiet success).
fn emit(bytes: &[u8], out: Option<&Path>, binary: bool) -> Result<()> {
    match out {
        Some(path) => write_atomic(path, bytes),
        None => {
            let stdout = std::io::stdout();
            if binary && stdout.is_terminal() {
                return Err(usage("refusing to write PNG bytes to a terminal; redirect (> world.png), pass -o FILE, or use --format ascii"));
            }
            let mut lock = stdout.lock();
            match lock.write_all(bytes).and_then(|_| lock.flush()) {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
                    Err(e).context("writing to standard output")
                }
                _ => Ok(()),
            }
        }
    }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    pathsearch_cli::write_atomic(path, bytes)
        .with_context(|| format!("cannot write {}", path.display()))
}

fn testset(a: TestsetArgs) -> Result<()> {
    if a.any_start && a.from_dir.is_none() {
        // clap's `requires` is not enforced next to the positional name
        return Err(usage(
            "--any-start applies to --from-dir DIR only; leave it out for a built-in set",
        ));
    }
    let p = params(a.size.as_deref(), a.corners.as_deref(), false)?;
    let size = GeneratedSize {
        worlds: a.worlds,
        starts: a.starts,
        first: a.first,
    };
    let set = match (&a.name, &a.from_dir) {
        // every error of a built-in set comes from the arguments
        (Some(name), _) => TestSet::builtin(name, size, &p).map_err(usage)?,
        (None, Some(dir)) => from_dir(dir, a.starts, a.any_start)?,
        (None, None) => return Err(usage("give a set name or --from-dir DIR")),
    };
    let set = match a.set_name {
        Some(name) => {
            let set = TestSet { name, ..set };
            set.check_shape()
                .map_err(|e| usage(format!("--name: {e}")))?;
            set
        }
        None => set,
    };
    emit(set.to_json().as_bytes(), a.output.as_deref(), false)
}

/// A test set from the PNG worlds of a folder, in file-name order. World paths are
/// stored as found (`DIR/NAME.png`).
fn from_dir(dir: &Path, starts: u32, any_start: bool) -> Result<TestSet> {
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot read folder {}", dir.display()))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("png")))
        .collect();
    files.sort();
    if files.is_empty() {
        bail!("{} holds no .png file", dir.display());
    }
    let mut worlds = Vec::new();
    let mut bad = Vec::new();
    for f in &files {
        let checked = World::read_png(f, None)
            .map_err(|e| e.to_string())
            .and_then(|w| match Layout::from_world(&w) {
                Ok(_) => Ok(w),
                Err(e) => Err(format!("{}: {e}", f.display())),
            });
        match checked {
            Ok(w) => worlds.push((
                worldgen::testset::WorldSource::File(f.display().to_string()),
                w,
            )),
            Err(e) => bad.push(e),
        }
    }
    if !bad.is_empty() {
        for b in &bad[1..] {
            eprintln!("worldgen: {b}");
        }
        bail!(
            "{} ({} of {} files are not valid worlds)",
            bad[0],
            bad.len(),
            files.len()
        );
    }
    let filter = if any_start {
        worldgen::testset::StartFilter::Any
    } else {
        worldgen::testset::StartFilter::Corner
    };
    let name = dir
        .file_name()
        .map_or("user".into(), |n| n.to_string_lossy().into_owned());
    let description = format!(
        "{} user worlds from {}, up to {starts} starts each{}",
        worlds.len(),
        dir.display(),
        if any_start {
            ""
        } else {
            " whose route passes at least one corner"
        }
    );
    Ok(TestSet::from_worlds(
        &name,
        &description,
        worlds,
        filter,
        Some(starts as usize),
    )?)
}

/// `worldgen check FILE`: a PNG world (by its signature) or a test set (JSON).
fn check(a: CheckArgs) -> Result<()> {
    let size = parse_size(&a.size).map_err(usage)?;
    let name = if worldgen::fsutil::is_stdin(&a.file) {
        "standard input".to_string()
    } else {
        a.file.display().to_string()
    };
    let cap = worldgen::fsutil::MAX_PNG_BYTES.max(worldgen::fsutil::MAX_TESTSET_BYTES);
    let bytes = worldgen::read_capped(&a.file, cap, "a PNG world or a test set")?;
    let first = bytes.iter().find(|b| !b.is_ascii_whitespace());
    if first == Some(&b'{') {
        let set = TestSet::from_json(&bytes, &name)?;
        let base = match a.file.parent() {
            Some(p) if !worldgen::fsutil::is_stdin(&a.file) => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        set.load_worlds(&base)?;
        return say(&format!(
            "{name}: ok: test set {}, {} worlds, {} starts (view {}, mean distance {:.1}), every world matching its sha256 and every start the start rule\n",
            set.name,
            set.worlds.len(),
            set.starts.len(),
            set.view,
            set.mean_distance()
        ));
    }
    let world = World::from_png(&bytes, Some(size)).with_context(|| name.clone())?;
    let path = world.cells().iter().filter(|c| c.is_on_path()).count();
    let targets = world.targets().len();
    let shape = match Layout::from_world(&world) {
        Ok(l) => format!("a line with {} corners", l.corners.len()),
        Err(e) => format!("not a simple line ({e})"),
    };
    let starts = worldgen::valid_starts(&world, 7).len();
    say(&format!(
        "{name}: ok: {}x{}, {path} path pixels at level {} ({targets} target), {shape}, {starts} valid starts\n",
        world.width(),
        world.height(),
        world.path_level()
    ))
}

fn datasets(a: DatasetsArgs) -> Result<()> {
    let files = worldgen::datasets::build();
    if let Some(dir) = a.write {
        std::fs::create_dir_all(dir.join("sets"))
            .and_then(|_| std::fs::create_dir_all(dir.join("worlds")))
            .with_context(|| format!("cannot create {}", dir.display()))?;
        for (rel, bytes) in &files {
            write_atomic(&dir.join(rel), bytes)?;
        }
        // remove stale generated files
        for sub in ["sets", "worlds"] {
            for entry in std::fs::read_dir(dir.join(sub))? {
                let rel = format!("{sub}/{}", entry?.file_name().to_string_lossy());
                if !files.iter().any(|(r, _)| *r == rel) {
                    std::fs::remove_file(dir.join(&rel))?;
                }
            }
        }
        return say(&format!(
            "wrote {} files to {}\n",
            files.len(),
            dir.display()
        ));
    }
    let dir = a.check.expect("clap requires --check or --write");
    if !dir.is_dir() {
        return Err(usage(format!(
            "{} is not a folder; pass the datasets folder, e.g. datasets/",
            dir.display()
        )));
    }
    let mut problems = Vec::new();
    for (rel, bytes) in &files {
        match worldgen::read_capped(
            &dir.join(rel),
            worldgen::fsutil::MAX_PNG_BYTES,
            "a dataset file",
        ) {
            Ok(found) if found == *bytes => {}
            Ok(_) => problems.push(format!("{rel} differs from the generator")),
            Err(_) => problems.push(format!("{rel} is missing")),
        }
    }
    for sub in ["sets", "worlds"] {
        if let Ok(entries) = std::fs::read_dir(dir.join(sub)) {
            let mut names: Vec<String> = entries
                .filter_map(|e| e.ok())
                .map(|e| format!("{sub}/{}", e.file_name().to_string_lossy()))
                .collect();
            names.sort();
            for rel in names {
                if !files.iter().any(|(r, _)| *r == rel) {
                    problems.push(format!("{rel} is not made by the generator"));
                }
            }
        }
    }
    if problems.is_empty() {
        say(&format!(
            "datasets ok: {} files match the generator\n",
            files.len()
        ))
    } else {
        for p in &problems[1..] {
            eprintln!("worldgen: {}: {p}", dir.display());
        }
        bail!(
            "{}: {} ({} problems; run worldgen datasets --write {} to regenerate)",
            dir.display(),
            problems[0],
            problems.len(),
            dir.display()
        )
    }
}
