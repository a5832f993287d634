//! The tidy test: ARCHITECTURE.md's invariants, checked by reading the source
//! tree (as rust-analyzer's `tidy.rs` does). Every failure names the file, the
//! line and the rule.
//!
//! The rules:
//!
//! * `import-circle`: no circle of references between the top-level modules
//!   (files) of one crate, counting `use crate::m`, `crate::m::` paths and
//!   `super::` (a crate root that defines items is a node of its own);
//! * `crate-dependency`: worldgen depends on no workspace crate (its binary
//!   alone, behind the `cli` feature, on `pathsearch-cli`), agent only on
//!   worldgen, bench-suite on agent, worldgen, `pathsearch-cli` and
//!   `pathsearch-stats` (which, like `pathsearch-cli`, depends on none), and every
//!   dependent reads worldgen without its default (`cli`) feature;
//! * text rules over the code (comments left out): no `std::fs` or `File::`
//!   in agent/src, no `rayon` outside bench-suite, no `thread_rng` or
//!   `rand::rng()`, no `mul_add` outside agent/src/kernels.rs, no clap or
//!   anyhow in worldgen's library files, no `#[ignore]`;
//! * `comment-history` over the comments: no issue references (`#12`, `issue
//!   12`) and no dates;
//! * `duplicate-type`: no two structs, enums or traits of the same name in one
//!   crate.

use regex::Regex;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Today's violations, each as (rule, where, what): `where` is the file of a
/// text rule (any number of its lines) or the crate of a circle or a
/// duplicate name; `what` is empty for a text rule, the modules of the circle
/// (sorted, as the failure prints them) or the type's name. They are in the
/// crates whose restructuring is under way. THIS LIST MUST SHRINK TO EMPTY:
/// never add to it; an entry that no longer occurs fails the test, so remove
/// it (or narrow it to what the failure prints) with the code it names.
const KNOWN_VIOLATIONS: &[(&str, &str, &str)] = &[];

/// The crates whose files are read: (name, source folder).
const CRATES: &[(&str, &str)] = &[
    ("worldgen", "worldgen/src"),
    ("agent", "agent/src"),
    ("bench-suite", "bench-suite/src"),
    ("pathsearch-cli", "cli/src"),
    ("pathsearch-stats", "stats/src"),
    ("pathsearch-python", "python/src"),
];

/// The workspace crates each package may depend on (`[dependencies]` and
/// `[build-dependencies]`), and the optional ones its binary alone needs.
const ALLOWED_DEPENDENCIES: &[(&str, &[&str], &[&str])] = &[
    ("worldgen/Cargo.toml", &[], &["pathsearch-cli"]),
    ("agent/Cargo.toml", &["worldgen"], &[]),
    (
        "bench-suite/Cargo.toml",
        &["agent", "worldgen", "pathsearch-cli", "pathsearch-stats"],
        &[],
    ),
    ("cli/Cargo.toml", &[], &[]),
    ("stats/Cargo.toml", &[], &[]),
    (
        "python/Cargo.toml",
        &["agent", "worldgen", "pathsearch-stats"],
        &[],
    ),
];

/// The packages of this repository, by name.
const WORKSPACE_CRATES: &[&str] = &[
    "worldgen",
    "agent",
    "bench-suite",
    "pathsearch-cli",
    "pathsearch-stats",
    "pathsearch-tests",
    "pathsearch-benches",
    "pathsearch-python",
];

/// One broken rule: where, which rule, and the key its allow-list entry uses
/// (`what`: the file for text rules, the circle or the type name otherwise).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Violation {
    /// The rule's name, as in [`KNOWN_VIOLATIONS`].
    rule: &'static str,
    /// A file (relative to the repository) or a crate name.
    place: String,
    /// What the allow-list matches beyond the rule and the place.
    what: String,
    /// The whole message: `file:line: rule: detail`.
    message: String,
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is inside the repository")
        .to_path_buf()
}

/// Every `.rs` file under `dir` (relative to the repository), sorted, without
/// build output and without this file.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let root = root();
    let mut files: Vec<PathBuf> = walkdir::WalkDir::new(root.join(dir))
        .into_iter()
        .filter_entry(|e| {
            let name = e.file_name().to_string_lossy();
            !(e.file_type().is_dir() && (name == "target" || name.starts_with('.')))
        })
        .filter_map(Result::ok)
        .filter(|e| e.file_type().is_file() && e.path().extension().is_some_and(|x| x == "rs"))
        .map(|e| e.path().strip_prefix(&root).unwrap().to_path_buf())
        .filter(|p| p != Path::new("tests/tidy.rs"))
        .collect();
    files.sort();
    files
}

fn read(rel: &Path) -> String {
    std::fs::read_to_string(root().join(rel))
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", rel.display()))
}

/// A line split into its code and its comment (`//` to the end, outside a
/// string literal; block comments are not used in this tree).
fn split_comment(line: &str) -> (&str, &str) {
    let bytes = line.as_bytes();
    let mut in_str = false;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'\\' if in_str => i += 1,
            b'"' => in_str = !in_str,
            b'\'' if !in_str => {
                // a char literal such as '"' or '\\'
                if bytes.get(i + 2) == Some(&b'\'') {
                    i += 2;
                } else if bytes.get(i + 1) == Some(&b'\\') && bytes.get(i + 3) == Some(&b'\'') {
                    i += 3;
                }
            }
            b'/' if !in_str && bytes.get(i + 1) == Some(&b'/') => {
                return (&line[..i], &line[i..]);
            }
            _ => {}
        }
        i += 1;
    }
    (line, "")
}

/// The code of a line without the contents of its string literals, so that
/// a message mentioning `rayon` is not a use of it.
fn without_strings(code: &str) -> String {
    let mut out = String::with_capacity(code.len());
    let mut in_str = false;
    let mut chars = code.chars();
    while let Some(c) = chars.next() {
        match c {
            '\\' if in_str => {
                chars.next();
            }
            '"' => {
                in_str = !in_str;
                out.push('"');
            }
            _ if in_str => {}
            _ => out.push(c),
        }
    }
    out
}

// ---------------------------------------------------------------------------
// text rules

/// A rule over the code of some files: a pattern that must not occur.
struct TextRule {
    rule: &'static str,
    pattern: &'static str,
    /// Whether the rule reads a file (relative path, `/`-separated).
    applies: fn(&str) -> bool,
    why: &'static str,
}

const TEXT_RULES: &[TextRule] = &[
    TextRule {
        rule: "agent-no-files",
        pattern: r"std::fs\b|\bFile::",
        applies: |f| f.starts_with("agent/src/"),
        why: "agent never touches files; hand bytes to a callback",
    },
    TextRule {
        rule: "rayon-only-in-bench-suite",
        pattern: r"\brayon\b",
        applies: |f| !f.starts_with("bench-suite/"),
        why: "only bench-suite runs many threads",
    },
    TextRule {
        rule: "seeded-randomness",
        pattern: r"\bthread_rng\b|\brand::rng\(\)",
        applies: |_| true,
        why: "every random draw comes from an explicitly seeded ChaCha stream",
    },
    TextRule {
        rule: "mul-add-only-in-kernels",
        pattern: r"\bmul_add\b",
        applies: |f| f != "agent/src/kernels.rs",
        why: "every fused sum goes through agent/src/kernels.rs",
    },
    TextRule {
        rule: "worldgen-library-no-cli",
        pattern: r"\b(clap|anyhow|pathsearch_cli)\b",
        applies: |f| f.starts_with("worldgen/src/") && f != "worldgen/src/main.rs",
        why: "worldgen's library has no command-line dependency (its binary alone, feature `cli`)",
    },
    TextRule {
        rule: "no-ignored-tests",
        pattern: r"#\[ignore\b",
        applies: |_| true,
        why: "slow tests go to the slow tier (feature `slow-tests`), not #[ignore]",
    },
];

/// The folders whose `.rs` files the text rules read.
const TEXT_DIRS: &[&str] = &[
    "worldgen",
    "agent",
    "bench-suite",
    "cli",
    "tests",
    "benches",
    "python/src",
];

fn text_violations(files: &[PathBuf]) -> Vec<Violation> {
    let rules: Vec<(&TextRule, Regex)> = TEXT_RULES
        .iter()
        .map(|r| (r, Regex::new(r.pattern).unwrap()))
        .collect();
    let issue = Regex::new(r"(?i)(^|[^\w&])#\d{1,5}\b|\bissues?\s+#?\d+").unwrap();
    let date = Regex::new(r"\b(19|20)\d\d-(0[1-9]|1[0-2])(-\d\d)?\b").unwrap();
    let mut out = Vec::new();
    for rel in files {
        let name = rel.to_string_lossy().replace('\\', "/");
        for (i, line) in read(rel).lines().enumerate() {
            let (code, comment) = split_comment(line);
            let code = without_strings(code);
            for (r, re) in &rules {
                if (r.applies)(&name) && re.is_match(&code) {
                    out.push(Violation {
                        rule: r.rule,
                        place: name.clone(),
                        what: String::new(),
                        message: format!(
                            "{name}:{}: {}: {} ({})",
                            i + 1,
                            r.rule,
                            line.trim(),
                            r.why
                        ),
                    });
                }
            }
            if issue.is_match(comment) || date.is_match(comment) {
                out.push(Violation {
                    rule: "comment-history",
                    place: name.clone(),
                    what: String::new(),
                    message: format!(
                        "{name}:{}: comment-history: {} (no issue numbers or dated history in code comments; the history is in git)",
                        i + 1,
                        comment.trim()
                    ),
                });
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------
// import circles

/// One crate's files as modules: `name` is the top-level module a file
/// belongs to (`root` for lib.rs or main.rs).
struct ModuleFile {
    rel: PathBuf,
    module: String,
    /// Nesting of the file below its top-level module (0 for `src/m.rs`).
    depth: usize,
}

const ROOT: &str = "root";

fn module_files(src: &str) -> Vec<ModuleFile> {
    let src_path = Path::new(src);
    rust_files(src_path)
        .into_iter()
        .map(|rel| {
            let inner = rel.strip_prefix(src_path).unwrap().to_path_buf();
            let parts: Vec<String> = inner
                .iter()
                .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
                .collect();
            let module = if parts.len() == 1 && (parts[0] == "lib" || parts[0] == "main") {
                ROOT.to_string()
            } else {
                parts[0].clone()
            };
            let depth = match parts.last().map(String::as_str) {
                _ if parts.len() == 1 => 0,
                Some("mod") => parts.len() - 2,
                _ => parts.len() - 1,
            };
            ModuleFile { rel, module, depth }
        })
        .collect()
}

/// The first segment of every path of a `use` tree or path after `crate::`,
/// `super::` or a bare module name: `{a::b, c}` gives `a` and `c`.
fn first_segments(rest: &str) -> Vec<String> {
    let rest = rest.trim_start();
    if let Some(inner) = rest.strip_prefix('{') {
        let mut depth = 0;
        let mut items = Vec::new();
        let mut start = 0;
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    items.push(&inner[start..i]);
                    break;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    items.push(&inner[start..i]);
                    start = i + 1;
                }
                _ => {}
            }
        }
        return items
            .into_iter()
            .flat_map(|item| first_segments(item.trim()))
            .collect();
    }
    let ident: String = rest
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect();
    if ident.is_empty() || ident == "self" {
        Vec::new()
    } else {
        vec![ident]
    }
}

/// The names the crate root re-exports, by the module they come from
/// (`pub use m::{A, B}` gives A -> m and B -> m), and the modules it declares.
fn root_names(root_text: &str) -> (BTreeMap<String, String>, BTreeSet<String>) {
    let mut reexports = BTreeMap::new();
    let mut modules = BTreeSet::new();
    let decl = Regex::new(r"^\s*(pub(\([^)]*\))?\s+)?mod\s+(\w+)\s*;").unwrap();
    for line in root_text.lines() {
        if let Some(c) = decl.captures(line) {
            modules.insert(c[3].to_string());
        }
    }
    for stmt in statements(root_text) {
        let Some(rest) = stmt.text.trim().strip_prefix("pub use ") else {
            continue;
        };
        let rest = rest
            .trim_start_matches("crate::")
            .trim_start_matches("self::");
        let Some((module, tail)) = rest.split_once("::") else {
            continue;
        };
        for name in leaf_names(tail) {
            reexports.insert(name, module.to_string());
        }
    }
    (reexports, modules)
}

/// The last segment (or `as` name) of every path of a `use` tree.
fn leaf_names(tree: &str) -> Vec<String> {
    let cleaned: String = tree
        .chars()
        .map(|c| if "{},;".contains(c) { ' ' } else { c })
        .collect();
    let words: Vec<&str> = cleaned.split_whitespace().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < words.len() {
        if words.get(i + 1) == Some(&"as") {
            if let Some(alias) = words.get(i + 2) {
                out.push(alias.to_string());
            }
            i += 3;
            continue;
        }
        if let Some(last) = words[i].rsplit("::").next() {
            if !last.is_empty() && last != "self" && last != "*" {
                out.push(last.to_string());
            }
        }
        i += 1;
    }
    out
}

/// One `use` statement or one line of code, with the line it starts on and
/// the nesting of inline modules it sits in.
struct Statement {
    text: String,
    line: usize,
    inline_depth: usize,
}

/// The code of a file (comments and strings removed) as statements: a `use`
/// statement joined over its lines, any other line on its own.
fn statements(text: &str) -> Vec<Statement> {
    let inline_mod = Regex::new(r"^\s*(pub(\([^)]*\))?\s+)?mod\s+\w+\s*\{").unwrap();
    let mut out: Vec<Statement> = Vec::new();
    let mut open_mods: Vec<usize> = Vec::new();
    let mut pending: Option<Statement> = None;
    for (i, line) in text.lines().enumerate() {
        let code = without_strings(split_comment(line).0);
        let indent = line.len() - line.trim_start().len();
        if let Some(&top) = open_mods.last() {
            if code.trim() == "}" && indent == top {
                open_mods.pop();
                continue;
            }
        }
        if let Some(mut p) = pending.take() {
            p.text.push(' ');
            p.text.push_str(code.trim());
            if code.contains(';') {
                out.push(p);
            } else {
                pending = Some(p);
            }
            continue;
        }
        let s = Statement {
            text: code.trim().to_string(),
            line: i + 1,
            inline_depth: open_mods.len(),
        };
        if inline_mod.is_match(&code) && !code.contains('}') {
            open_mods.push(indent);
        }
        let trimmed = code.trim_start();
        let is_use = trimmed.starts_with("use ")
            || trimmed.starts_with("pub use ")
            || trimmed.starts_with("pub(crate) use ");
        if is_use && !code.contains(';') {
            pending = Some(s);
        } else {
            out.push(s);
        }
    }
    out.extend(pending);
    out
}

/// An edge of the module graph: `from` refers to `to` first at `rel:line`.
type Edges = BTreeMap<(String, String), (String, usize)>;

fn module_edges(src: &str) -> Edges {
    let files = module_files(src);
    let root_file = files
        .iter()
        .find(|f| f.module == ROOT)
        .unwrap_or_else(|| panic!("{src} has no lib.rs or main.rs"));
    let (reexports, declared) = root_names(&read(&root_file.rel));
    let modules: BTreeSet<String> = files
        .iter()
        .map(|f| f.module.clone())
        .filter(|m| m != ROOT)
        .chain(declared.iter().cloned())
        .collect();
    let resolve = |name: &str| -> String {
        if modules.contains(name) {
            name.to_string()
        } else if let Some(m) = reexports.get(name) {
            m.clone()
        } else {
            ROOT.to_string()
        }
    };
    let crate_path = Regex::new(r"\bcrate::").unwrap();
    let super_path = Regex::new(r"\b((?:super::)+)").unwrap();
    let bare_path = Regex::new(r"(?:^|[^\w:])(\w+)::").unwrap();
    let mut edges = Edges::new();
    for f in &files {
        let name = f.rel.to_string_lossy().replace('\\', "/");
        for st in statements(&read(&f.rel)) {
            let t = st.text.trim();
            if f.module == ROOT
                && (t.starts_with("pub use ") || t.starts_with("mod ") || t.starts_with("pub mod "))
            {
                // the root declares and re-exports its modules
                continue;
            }
            let mut targets = Vec::new();
            for m in crate_path.find_iter(&st.text) {
                targets.extend(
                    first_segments(&st.text[m.end()..])
                        .iter()
                        .map(|n| resolve(n)),
                );
            }
            for c in super_path.captures_iter(&st.text) {
                let ups = c[1].matches("super::").count();
                let depth = f.depth + st.inline_depth;
                let rest = &st.text[c.get(1).unwrap().end()..];
                if ups > depth {
                    // above the top-level module: the crate root
                    targets.extend(first_segments(rest).iter().map(|n| resolve(n)));
                }
            }
            if f.module == ROOT {
                // at the root, a module is named by its bare name
                for c in bare_path.captures_iter(&st.text) {
                    if modules.contains(&c[1]) {
                        targets.push(c[1].to_string());
                    }
                }
            }
            for to in targets {
                if to != f.module {
                    edges
                        .entry((f.module.clone(), to))
                        .or_insert((name.clone(), st.line));
                }
            }
        }
    }
    edges
}

/// The strongly connected components of more than one module (Tarjan's
/// algorithm), each sorted, in sorted order.
fn circles(edges: &Edges) -> Vec<Vec<String>> {
    let nodes: BTreeSet<&String> = edges.keys().flat_map(|(a, b)| [a, b]).collect();
    let nodes: Vec<&String> = nodes.into_iter().collect();
    let index_of: BTreeMap<&String, usize> =
        nodes.iter().enumerate().map(|(i, n)| (*n, i)).collect();
    let mut adj = vec![Vec::new(); nodes.len()];
    for (a, b) in edges.keys() {
        adj[index_of[a]].push(index_of[b]);
    }
    struct Tarjan<'a> {
        adj: &'a [Vec<usize>],
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on_stack: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        out: Vec<Vec<usize>>,
    }
    fn visit(t: &mut Tarjan, v: usize) {
        t.index[v] = Some(t.next);
        t.low[v] = t.next;
        t.next += 1;
        t.stack.push(v);
        t.on_stack[v] = true;
        for &w in &t.adj[v].clone() {
            match t.index[w] {
                None => {
                    visit(t, w);
                    t.low[v] = t.low[v].min(t.low[w]);
                }
                Some(iw) if t.on_stack[w] => t.low[v] = t.low[v].min(iw),
                _ => {}
            }
        }
        if Some(t.low[v]) == t.index[v] {
            let mut scc = Vec::new();
            loop {
                let w = t.stack.pop().unwrap();
                t.on_stack[w] = false;
                scc.push(w);
                if w == v {
                    break;
                }
            }
            if scc.len() > 1 {
                t.out.push(scc);
            }
        }
    }
    let mut t = Tarjan {
        adj: &adj,
        index: vec![None; nodes.len()],
        low: vec![0; nodes.len()],
        on_stack: vec![false; nodes.len()],
        stack: Vec::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in 0..nodes.len() {
        if t.index[v].is_none() {
            visit(&mut t, v);
        }
    }
    let mut out: Vec<Vec<String>> = t
        .out
        .into_iter()
        .map(|scc| {
            let mut names: Vec<String> = scc.into_iter().map(|i| nodes[i].clone()).collect();
            names.sort();
            names
        })
        .collect();
    out.sort();
    out
}

/// One circle through the first module of `scc`, as the edges it follows:
/// the shortest way back by breadth-first search inside the component.
fn one_circle(scc: &[String], edges: &Edges) -> Vec<(String, String)> {
    let inside: BTreeSet<&String> = scc.iter().collect();
    let start = &scc[0];
    let mut prev: BTreeMap<&String, &String> = BTreeMap::new();
    let mut queue = std::collections::VecDeque::from([start]);
    while let Some(v) = queue.pop_front() {
        for (a, b) in edges.keys() {
            if a == v && inside.contains(b) {
                if b == start {
                    let mut path = vec![(a.clone(), b.clone())];
                    let mut at = a;
                    while at != start {
                        let p = prev[at];
                        path.push((p.clone(), at.clone()));
                        at = p;
                    }
                    path.reverse();
                    return path;
                }
                if !prev.contains_key(b) {
                    prev.insert(b, v);
                    queue.push_back(b);
                }
            }
        }
    }
    unreachable!("a strongly connected component has a circle through each member")
}

fn circle_violations() -> Vec<Violation> {
    let mut out = Vec::new();
    for (krate, src) in CRATES {
        let edges = module_edges(src);
        for scc in circles(&edges) {
            let path = one_circle(&scc, &edges);
            let (file, line) = &edges[&path[0]];
            let steps: Vec<String> = path
                .iter()
                .map(|e| {
                    let (f, l) = &edges[e];
                    format!("{} -> {} ({f}:{l})", e.0, e.1)
                })
                .collect();
            out.push(Violation {
                rule: "import-circle",
                place: krate.to_string(),
                what: scc.join(", "),
                message: format!(
                    "{file}:{line}: import-circle: modules {{{}}} of {krate} refer to each other: {}; move what both need into one of them or a module below both",
                    scc.join(", "),
                    steps.join(", ")
                ),
            });
        }
    }
    out
}

// ---------------------------------------------------------------------------
// crate dependencies

fn dependency_violations() -> Vec<Violation> {
    let mut out = Vec::new();
    let workspace: toml::Table = read(Path::new("Cargo.toml")).parse().unwrap();
    let ws_deps = workspace["workspace"]["dependencies"].as_table().unwrap();
    for (manifest, allowed, optional_allowed) in ALLOWED_DEPENDENCIES {
        let text = read(Path::new(manifest));
        let table: toml::Table = text
            .parse()
            .unwrap_or_else(|e| panic!("{manifest} is not TOML: {e}"));
        let line_of = |name: &str| {
            text.lines()
                .position(|l| {
                    l.trim_start().starts_with(&format!("{name} "))
                        || l.trim_start().starts_with(&format!("{name}."))
                        || l.trim_start().starts_with(&format!("{name}="))
                })
                .map_or(1, |i| i + 1)
        };
        for section in ["dependencies", "build-dependencies"] {
            let Some(deps) = table.get(section).and_then(|d| d.as_table()) else {
                continue;
            };
            for (name, spec) in deps {
                let package = spec
                    .get("package")
                    .and_then(|p| p.as_str())
                    .unwrap_or(name)
                    .to_string();
                if !WORKSPACE_CRATES.contains(&package.as_str()) {
                    continue;
                }
                let optional = spec.get("optional").and_then(|o| o.as_bool()) == Some(true);
                let ok = allowed.contains(&package.as_str())
                    || (optional && optional_allowed.contains(&package.as_str()));
                if !ok {
                    out.push(Violation {
                        rule: "crate-dependency",
                        place: manifest.to_string(),
                        what: package.clone(),
                        message: format!(
                            "{manifest}:{}: crate-dependency: [{section}] names {package}; allowed: {allowed:?}{} (ARCHITECTURE.md: data flows worldgen <- agent <- bench-suite)",
                            line_of(name),
                            if optional_allowed.is_empty() { String::new() } else { format!(", optional for the binary: {optional_allowed:?}") }
                        ),
                    });
                }
                // worldgen without its `cli` feature: inherited from the
                // workspace's entry, or said in the manifest
                if package == "worldgen" {
                    let inherited = spec.get("workspace").and_then(|w| w.as_bool()) == Some(true);
                    let from = if inherited {
                        ws_deps.get("worldgen")
                    } else {
                        Some(spec)
                    };
                    let defaults = from
                        .and_then(|s| s.get("default-features"))
                        .and_then(|d| d.as_bool())
                        .unwrap_or(true);
                    if defaults {
                        out.push(Violation {
                            rule: "crate-dependency",
                            place: manifest.to_string(),
                            what: "worldgen default features".into(),
                            message: format!(
                                "{manifest}:{}: crate-dependency: worldgen with its default features pulls its command line (clap, anyhow) into {manifest}; add default-features = false",
                                line_of(name)
                            ),
                        });
                    }
                }
            }
        }
    }
    // worldgen's command-line crates are optional, behind `cli`
    let text = read(Path::new("worldgen/Cargo.toml"));
    let table: toml::Table = text.parse().unwrap();
    for name in ["clap", "anyhow", "pathsearch-cli"] {
        let optional = table["dependencies"]
            .get(name)
            .and_then(|d| d.get("optional"))
            .and_then(|o| o.as_bool())
            == Some(true);
        let present = table["dependencies"].get(name).is_some();
        if present && !optional {
            out.push(Violation {
                rule: "crate-dependency",
                place: "worldgen/Cargo.toml".into(),
                what: name.into(),
                message: format!(
                    "worldgen/Cargo.toml:{}: crate-dependency: {name} is a dependency of the library; make it optional and enable it with the `cli` feature",
                    text.lines().position(|l| l.starts_with(name)).map_or(1, |i| i + 1)
                ),
            });
        }
    }
    out
}

// ---------------------------------------------------------------------------
// duplicate type names

fn duplicate_type_violations() -> Vec<Violation> {
    let decl =
        Regex::new(r"^\s*(?:pub(?:\([^)]*\))?\s+)?(?:struct|enum|trait|union)\s+([A-Za-z_]\w*)")
            .unwrap();
    let mut out = Vec::new();
    for (krate, src) in CRATES {
        let mut seen: BTreeMap<String, Vec<(String, usize)>> = BTreeMap::new();
        for rel in rust_files(Path::new(src)) {
            let name = rel.to_string_lossy().replace('\\', "/");
            for (i, line) in read(&rel).lines().enumerate() {
                let code = without_strings(split_comment(line).0);
                if let Some(c) = decl.captures(&code) {
                    seen.entry(c[1].to_string())
                        .or_default()
                        .push((name.clone(), i + 1));
                }
            }
        }
        for (ty, places) in seen {
            if places.len() > 1 {
                let all: Vec<String> = places.iter().map(|(f, l)| format!("{f}:{l}")).collect();
                out.push(Violation {
                    rule: "duplicate-type",
                    place: krate.to_string(),
                    what: ty.clone(),
                    message: format!(
                        "{}:{}: duplicate-type: {krate} has {} types named {ty} ({}); give each its own name",
                        places[1].0,
                        places[1].1,
                        places.len(),
                        all.join(", ")
                    ),
                });
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------

fn all_violations() -> Vec<Violation> {
    let files: Vec<PathBuf> = TEXT_DIRS
        .iter()
        .flat_map(|d| rust_files(Path::new(d)))
        .collect();
    let mut all = text_violations(&files);
    all.extend(circle_violations());
    all.extend(dependency_violations());
    all.extend(duplicate_type_violations());
    all
}

fn known(v: &Violation) -> bool {
    KNOWN_VIOLATIONS
        .iter()
        .any(|&(rule, place, what)| v.rule == rule && v.place == place && v.what == what)
}

#[test]
fn the_tree_keeps_the_invariants_of_architecture_md() {
    let all = all_violations();
    let mut problems: Vec<String> = all
        .iter()
        .filter(|v| !known(v))
        .map(|v| v.message.clone())
        .collect();
    for &(rule, place, what) in KNOWN_VIOLATIONS {
        if !all
            .iter()
            .any(|v| v.rule == rule && v.place == place && v.what == what)
        {
            problems.push(format!(
                "tests/tidy.rs: KNOWN_VIOLATIONS: ({rule:?}, {place:?}, {what:?}) no longer occurs; remove it from the list"
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "{} tidy problem(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
}

// ---------------------------------------------------------------------------
// the readers the rules rely on

#[test]
fn split_comment_cuts_at_the_first_comment_outside_a_string() {
    fn check(line: &str, code: &str, comment: &str) {
        assert_eq!(split_comment(line), (code, comment), "{line:?}");
    }
    check("let a = 1; // one", "let a = 1; ", "// one");
    check(
        r#"let u = "http://x"; // y"#,
        r#"let u = "http://x"; "#,
        "// y",
    );
    check(r#"let q = '"'; // z"#, r#"let q = '"'; "#, "// z");
    check("/// doc", "", "/// doc");
    check("no comment", "no comment", "");
}

#[test]
fn first_segments_reads_every_branch_of_a_use_tree() {
    fn check(rest: &str, expected: &[&str]) {
        assert_eq!(first_segments(rest), expected, "{rest:?}");
    }
    check("spec::{Kind, WorldSpec};", &["spec"]);
    check(
        "{cell::Cell, geom::{DIRS, manhattan}, World};",
        &["cell", "geom", "World"],
    );
    check("{self, x}", &["x"]);
    check("", &[]);
}

#[test]
fn leaf_names_reads_the_names_a_pub_use_exports() {
    fn check(tree: &str, expected: &[&str]) {
        assert_eq!(leaf_names(tree), expected, "{tree:?}");
    }
    check("{Kind, WorldSpec as Spec};", &["Kind", "Spec"]);
    check("Cell;", &["Cell"]);
    check("{inner::Deep, self};", &["Deep"]);
}

#[test]
fn circles_finds_each_component_of_modules_that_refer_to_each_other() {
    fn check(pairs: &[(&str, &str)], expected: &[&[&str]]) {
        let edges: Edges = pairs
            .iter()
            .map(|(a, b)| ((a.to_string(), b.to_string()), ("f.rs".to_string(), 1)))
            .collect();
        let found = circles(&edges);
        let want: Vec<Vec<String>> = expected
            .iter()
            .map(|c| c.iter().map(|s| s.to_string()).collect())
            .collect();
        assert_eq!(found, want, "{pairs:?}");
        for scc in &found {
            let path = one_circle(scc, &edges);
            assert_eq!(path.first().unwrap().0, path.last().unwrap().1, "{path:?}");
        }
    }
    check(&[("a", "b"), ("b", "c")], &[]);
    check(&[("a", "b"), ("b", "a")], &[&["a", "b"]]);
    check(
        &[
            ("a", "b"),
            ("b", "c"),
            ("c", "a"),
            ("d", "e"),
            ("e", "d"),
            ("c", "d"),
        ],
        &[&["a", "b", "c"], &["d", "e"]],
    );
}

#[test]
fn statements_join_a_use_over_its_lines_and_count_inline_modules() {
    let text = "use crate::{\n    a::X,\n    b::Y,\n};\nfn f() {}\n\nmod tests {\n    use super::*;\n}\nfn g() {}\n";
    let st = statements(text);
    let view: Vec<(&str, usize, usize)> = st
        .iter()
        .map(|s| (s.text.as_str(), s.line, s.inline_depth))
        .collect();
    assert_eq!(
        view,
        [
            ("use crate::{ a::X, b::Y, };", 1, 0),
            ("fn f() {}", 5, 0),
            ("", 6, 0),
            ("mod tests {", 7, 0),
            ("use super::*;", 8, 1),
            ("fn g() {}", 10, 0),
        ]
    );
}
