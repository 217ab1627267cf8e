//! The library's modules import only downwards: every `crate::X` reference in a module must
//! name a module of a lower layer than its own, as `ARCHITECTURE.md` declares them (lines
//! `layer N: a b c` in its "Layers" section); in every crate of the repository the files of
//! one folder must not import each other in a cycle, nor the Python package's modules.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// `module -> layer` from ARCHITECTURE.md.
fn layers() -> BTreeMap<String, usize> {
    let arch = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../ARCHITECTURE.md");
    let text = std::fs::read_to_string(&arch).expect("ARCHITECTURE.md");
    let mut out = BTreeMap::new();
    for line in text.lines() {
        let Some(rest) = line.trim().strip_prefix("layer ") else { continue };
        let (n, mods) = rest.split_once(':').expect("`layer N: modules`");
        let n: usize = n.trim().parse().expect("a layer number");
        for m in mods.split_whitespace() {
            assert!(out.insert(m.to_string(), n).is_none(), "{m} is declared twice");
        }
    }
    assert!(!out.is_empty(), "ARCHITECTURE.md declares no layers");
    out
}

/// Every `.rs` file under `dir`, with its path relative to `src/`.
fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p.strip_prefix(src()).unwrap().to_path_buf());
        }
    }
}

/// The code of a file without comments and string literals' contents (so that doc text such
/// as "see crate::sim" does not count as an import).
fn code(text: &str) -> String {
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The names after `prefix` (`crate::` or `super::`): `prefix a::...` gives `a`, and
/// `prefix {a, b::c}` gives `a` and `b`.
fn referenced(code: &str, prefix: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let ident = |s: &str| s.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect::<String>();
    for (i, _) in code.match_indices(prefix) {
        let before = code[..i].chars().last();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let rest = &code[i + prefix.len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let inner = &group[..group.find('}').unwrap_or(group.len())];
            out.extend(inner.split(',').map(|p| ident(p.trim())).filter(|s| !s.is_empty()));
        } else {
            let name = ident(rest);
            if !name.is_empty() {
                out.insert(name);
            }
        }
    }
    out
}

/// The top-level module of a file (`sim/ode.rs` -> `sim`, `batch.rs` -> `batch`).
fn top(file: &Path) -> String {
    let first = file.components().next().unwrap().as_os_str().to_string_lossy().into_owned();
    first.trim_end_matches(".rs").to_string()
}

#[test]
fn modules_import_only_lower_layers() {
    let layers = layers();
    let mut all = Vec::new();
    files(&src(), &mut all);
    let mut violations = Vec::new();
    for f in all.iter().filter(|f| f.as_os_str() != "lib.rs") {
        let own = top(f);
        let Some(&own_layer) = layers.get(&own) else {
            violations.push(format!("{}: module `{own}` has no layer in ARCHITECTURE.md", f.display()));
            continue;
        };
        let text = code(&std::fs::read_to_string(src().join(f)).unwrap());
        for used in referenced(&text, "crate::") {
            if used == own {
                continue;
            }
            match layers.get(&used) {
                Some(&l) if l < own_layer => {}
                Some(&l) => {
                    violations.push(format!("{}: `{own}` (layer {own_layer}) uses `crate::{used}` (layer {l}): an upward or sideways import", f.display()))
                }
                None => violations.push(format!("{}: `crate::{used}` has no layer in ARCHITECTURE.md", f.display())),
            }
        }
    }
    assert!(violations.is_empty(), "layering violations:\n{}", violations.join("\n"));
}

/// Every `.rs` file under `dir`, relative to `root`.
fn files_under(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files_under(root, &p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p.strip_prefix(root).unwrap().to_path_buf());
        }
    }
}

/// A graph of files: `file -> files it uses`.
type Graph = BTreeMap<String, BTreeSet<String>>;

/// For each folder of the crate source `src` (the root included): the graph of its files
/// (`mod.rs`, `lib.rs` and `main.rs` are the folder itself, not a sibling) by
/// `crate::path::sibling` and `super::sibling` references.
fn sibling_graphs(src: &Path) -> BTreeMap<PathBuf, Graph> {
    let mut all = Vec::new();
    files_under(src, src, &mut all);
    let mut graphs: BTreeMap<PathBuf, Graph> = BTreeMap::new();
    for f in &all {
        let dir = f.parent().unwrap_or(Path::new("")).to_path_buf();
        let stem = f.file_stem().unwrap().to_string_lossy().into_owned();
        if ["mod", "lib", "main"].contains(&stem.as_str()) {
            continue;
        }
        let text = code(&std::fs::read_to_string(src.join(f)).unwrap());
        let module_path = match dir.as_os_str().is_empty() {
            true => "crate::".to_string(),
            false => format!("crate::{}::", dir.to_string_lossy().replace('/', "::")),
        };
        let mut uses = referenced(&text, &module_path);
        if !dir.as_os_str().is_empty() {
            uses.extend(referenced(&text, "super::"));
        }
        graphs.entry(dir).or_default().insert(stem, uses);
    }
    graphs
}

/// A cycle of `g` (its nodes in order, the first repeated at the end), by depth-first search.
fn find_cycle(g: &Graph) -> Option<Vec<String>> {
    fn visit<'a>(n: &'a String, g: &'a Graph, on_path: &mut Vec<&'a String>, done: &mut BTreeSet<&'a String>) -> Option<Vec<String>> {
        if let Some(i) = on_path.iter().position(|m| *m == n) {
            return Some(on_path[i..].iter().map(|s| s.to_string()).chain([n.clone()]).collect());
        }
        if !done.insert(n) {
            return None;
        }
        on_path.push(n);
        for m in g.get(n).into_iter().flatten().filter(|m| g.contains_key(*m) && *m != n) {
            if let Some(c) = visit(m, g, on_path, done) {
                return Some(c);
            }
        }
        on_path.pop();
        None
    }
    let mut done = BTreeSet::new();
    g.keys().find_map(|n| visit(n, g, &mut Vec::new(), &mut done))
}

/// The source folders of every Rust crate of the repository (the Python extension's too).
fn crate_sources() -> Vec<PathBuf> {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut out: Vec<PathBuf> = std::fs::read_dir(&crates).unwrap().map(|e| e.unwrap().path().join("src")).filter(|p| p.is_dir()).collect();
    out.sort();
    assert!(out.len() >= 7, "the crates: {out:?}");
    out
}

#[test]
fn no_cycle_between_files_of_one_folder_in_any_crate() {
    let mut cycles = Vec::new();
    for src in crate_sources() {
        for (dir, g) in sibling_graphs(&src) {
            if let Some(c) = find_cycle(&g) {
                cycles.push(format!("{}: {}", src.join(&dir).display(), c.join(" -> ")));
            }
        }
    }
    assert!(cycles.is_empty(), "files that import each other in a cycle:\n{}", cycles.join("\n"));
}

/// The modules of the Python package a module imports (`from .x import ...`,
/// `from . import x, y`), type-checking imports included.
fn python_imports(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines().map(str::trim) {
        let Some(rest) = line.strip_prefix("from .") else { continue };
        let Some((module, names)) = rest.split_once(" import ") else { continue };
        if module.is_empty() {
            out.extend(names.trim_matches(['(', ')']).split(',').map(|n| n.split_whitespace().next().unwrap_or("").to_string()).filter(|n| !n.is_empty()));
        } else {
            out.insert(module.split('.').next().unwrap().to_string());
        }
    }
    out
}

#[test]
fn no_cycle_between_the_python_packages_modules() {
    let pkg = Path::new(env!("CARGO_MANIFEST_DIR")).join("../selftrig-py/python/selftrig");
    let mut g = Graph::new();
    for e in std::fs::read_dir(&pkg).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "py") {
            let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
            if stem != "__init__" {
                g.insert(stem, python_imports(&std::fs::read_to_string(&p).unwrap()));
            }
        }
    }
    assert!(g.len() >= 5, "{g:?}");
    assert!(g["_scenario"].contains("_results"), "the scanner sees `from ._results import`");
    assert!(find_cycle(&g).is_none(), "Python modules that import each other in a cycle: {}", find_cycle(&g).unwrap().join(" -> "));
}

#[test]
fn a_cycle_is_found() {
    let g: Graph = [("a", vec!["b"]), ("b", vec!["c"]), ("c", vec!["a"]), ("d", vec!["a"])]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.into_iter().map(String::from).collect()))
        .collect();
    assert_eq!(find_cycle(&g), Some(vec!["a".into(), "b".into(), "c".into(), "a".into()]));
    assert_eq!(
        python_imports("from . import _selftrig, _toml\nfrom ._results import Results\n    from ._scenario import Scenario"),
        ["_results", "_scenario", "_selftrig", "_toml"].into_iter().map(String::from).collect()
    );
}

#[test]
fn the_checks_see_imports() {
    // The scanner itself: grouped and plain imports, comments ignored.
    let c = code("use crate::{sim::Settings, model};\nlet x = crate::batch::run(); // crate::design\n");
    let got = referenced(&c, "crate::");
    assert_eq!(got, ["batch", "model", "sim"].into_iter().map(String::from).collect());
}

/// The length in lines of every `fn` body of `code` (comments already removed), by brace
/// matching; string and character literals are skipped.
fn function_lengths(code: &str) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let t = line.trim_start();
        let Some(pos) = t.find("fn ") else { continue };
        let head = &t[..pos];
        let is_fn = head.split_whitespace().all(|w| ["pub", "pub(crate)", "const", "unsafe", "async", "extern"].contains(&w) || w.starts_with("pub("));
        if !is_fn {
            continue;
        }
        let name: String = t[pos + 3..].chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
        let (mut depth, mut started) = (0i64, false);
        for (j, l) in lines.iter().enumerate().skip(i) {
            let mut in_str = false;
            let mut prev = ' ';
            for c in l.chars() {
                match c {
                    '"' if prev != '\\' => in_str = !in_str,
                    '{' if !in_str => {
                        depth += 1;
                        started = true;
                    }
                    '}' if !in_str => depth -= 1,
                    _ => {}
                }
                prev = if prev == '\\' && c == '\\' { ' ' } else { c };
            }
            if started && depth == 0 {
                out.push((name.clone(), i + 1, j - i + 1));
                break;
            }
            if !started && l.trim_end().ends_with(';') {
                break;
            }
        }
    }
    out
}

#[test]
fn no_function_of_the_library_is_over_100_lines() {
    let mut all = Vec::new();
    files(&src(), &mut all);
    let mut long = Vec::new();
    for f in &all {
        let text = code(&std::fs::read_to_string(src().join(f)).unwrap());
        for (name, line, len) in function_lengths(&text) {
            if len > 100 {
                long.push(format!("{}:{line}: `{name}` is {len} lines", f.display()));
            }
        }
    }
    assert!(long.is_empty(), "functions over 100 lines (split them along their steps):\n{}", long.join("\n"));
}

#[test]
fn function_lengths_are_measured() {
    let c = "fn a() {\n    let s = \"}\";\n}\npub(crate) fn b(x: u8) -> u8 {\n    if x > 0 {\n        x\n    } else {\n        0\n    }\n}\n";
    assert_eq!(function_lengths(c), vec![("a".to_string(), 1, 3), ("b".to_string(), 4, 7)]);
}
