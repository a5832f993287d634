//! `worldgen`: generate, check and list path-search worlds and test sets.
//!
//! A thin binary: `main` maps errors to exit codes; `run` does the work through
//! the library.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use worldgen::testset::GeneratedSize;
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
  worldgen datasets --check datasets/";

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
        after_help = "Examples:\n  worldgen testset standard > standard.json\n  worldgen testset multi-corner --worlds 100 --starts 10 --corners 2..6 -o multi.json"
    )]
    Testset(TestsetArgs),
    /// Validate a world PNG and say what is wrong with it.
    #[command(after_help = "Example:\n  worldgen check my-world.png --size 70x70")]
    Check(CheckArgs),
    /// Write or check the checked-in datasets folder.
    #[command(
        after_help = "Examples:\n  worldgen datasets --check datasets/\n  worldgen datasets --write datasets/"
    )]
    Datasets(DatasetsArgs),
}

#[derive(Args, Debug)]
struct GenerateArgs {
    /// Kind of world: static, one-corner, rotated, multi-corner.
    #[arg(long, value_name = "KIND")]
    kind: Option<String>,
    /// Seed (unsigned 64-bit integer); the same seed gives the same bytes.
    #[arg(long, default_value_t = 0)]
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
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=32))]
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
    /// Generated sets: number of held-out worlds.
    #[arg(long, default_value_t = 100)]
    worlds: u32,
    /// Generated sets: starts per world (each needing at least one corner).
    #[arg(long, default_value_t = 10)]
    starts: u32,
    /// Generated sets: offset of the first seed within the test range (2^63 + FIRST).
    #[arg(long, default_value_t = 0)]
    first: u64,
    /// Generated sets: world size WxH.
    #[arg(long, value_name = "WxH")]
    size: Option<String>,
    /// multi-corner set: corner range MIN..MAX.
    #[arg(long, value_name = "MIN..MAX")]
    corners: Option<String>,
    /// Write to FILE (atomically) instead of standard output.
    #[arg(short = 'o', long, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct CheckArgs {
    /// The PNG file to check.
    file: PathBuf,
    /// Expected size WxH (default 70x70).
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

/// An error that has been reported already (by `check`), exit code 1.
#[derive(Debug)]
struct Reported;
impl std::fmt::Display for Reported {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("reported")
    }
}
impl std::error::Error for Reported {}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            let text = e.to_string();
            let first = text
                .lines()
                .next()
                .unwrap_or("bad arguments")
                .trim_start_matches("error: ");
            eprintln!("worldgen: {first} (see worldgen --help)");
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<Reported>() => ExitCode::from(1),
        Err(e) => {
            let msg: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            eprintln!("worldgen: {}", msg.join(": "));
            ExitCode::from(2)
        }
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
        p.size = parse_size(s)?;
    }
    if let Some(c) = corners {
        p.corners = Some(c.parse::<CornerRange>()?);
    }
    Ok(p)
}

fn generate(a: GenerateArgs) -> Result<()> {
    let Some(kind) = a.kind.as_deref() else {
        bail!("no --kind given; try worldgen --kind multi-corner --seed 7 > world.png (see worldgen --help)");
    };
    let kind: Kind = kind.parse()?;
    let mut p = params(a.size.as_deref(), a.corners.as_deref(), a.any_angle)?;
    p.target = a.target.parse::<TargetShape>()?;
    p.generator = a.generator.parse::<Generator>()?;
    let spec = WorldSpec::new(kind, a.seed, &p)?;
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
/// data on a terminal).
fn emit(bytes: &[u8], out: Option<&Path>, binary: bool) -> Result<()> {
    match out {
        Some(path) => write_atomic(path, bytes),
        None => {
            let stdout = std::io::stdout();
            if binary && stdout.is_terminal() {
                bail!("refusing to write PNG bytes to a terminal; redirect (> world.png), pass -o FILE, or use --format ascii");
            }
            let mut lock = stdout.lock();
            lock.write_all(bytes)
                .and_then(|_| lock.flush())
                .context("writing to standard output")
        }
    }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    worldgen::fsutil::write_atomic(path, bytes)
        .with_context(|| format!("cannot write {}", path.display()))
}

fn testset(a: TestsetArgs) -> Result<()> {
    let p = params(a.size.as_deref(), a.corners.as_deref(), false)?;
    if a.worlds == 0 || a.starts == 0 {
        bail!("--worlds and --starts must be at least 1");
    }
    let size = GeneratedSize {
        worlds: a.worlds,
        starts: a.starts,
        first: a.first,
    };
    let set = match (&a.name, &a.from_dir) {
        (Some(name), _) => TestSet::builtin(name, size, &p)?,
        (None, Some(dir)) => from_dir(dir, a.starts, a.any_start)?,
        (None, None) => bail!("give a set name or --from-dir DIR"),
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
        let checked = std::fs::read(f)
            .map_err(|e| e.to_string())
            .and_then(|b| World::from_png(&b, None).map_err(|e| e.to_string()))
            .and_then(|w| match Layout::from_world(&w) {
                Ok(_) => Ok(w),
                Err(e) => Err(e.to_string()),
            });
        match checked {
            Ok(w) => worlds.push((
                worldgen::testset::WorldSource::File(f.display().to_string()),
                w,
            )),
            Err(e) => bad.push(format!("{}: {e}", f.display())),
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

fn check(a: CheckArgs) -> Result<()> {
    let size = parse_size(&a.size)?;
    let bytes =
        std::fs::read(&a.file).with_context(|| format!("cannot read {}", a.file.display()))?;
    match World::from_png(&bytes, Some(size)) {
        Ok(world) => {
            let path = world.cells().iter().filter(|c| c.is_on_path()).count();
            let targets = world.targets().len();
            let shape = match Layout::from_world(&world) {
                Ok(l) => format!("a line with {} corners", l.corners.len()),
                Err(e) => format!("not a simple line ({e})"),
            };
            let starts = worldgen::valid_starts(&world, 7).len();
            println!(
                "{}: ok: {}x{}, {path} path pixels at level {} ({targets} target), {shape}, {starts} valid starts",
                a.file.display(),
                world.width(),
                world.height(),
                world.path_level()
            );
            Ok(())
        }
        Err(e) => {
            eprintln!("worldgen: {}: {e}", a.file.display());
            Err(Reported.into())
        }
    }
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
        println!("wrote {} files to {}", files.len(), dir.display());
        return Ok(());
    }
    let dir = a.check.expect("clap requires --check or --write");
    if !dir.is_dir() {
        bail!(
            "{} is not a folder; pass the datasets folder, e.g. datasets/",
            dir.display()
        );
    }
    let mut problems = Vec::new();
    for (rel, bytes) in &files {
        match std::fs::read(dir.join(rel)) {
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
        println!("datasets ok: {} files match the generator", files.len());
        Ok(())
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
