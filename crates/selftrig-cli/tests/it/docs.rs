//! The README and the book (`docs/src`) against the program: every shell command they show is
//! run, its exit status and the lines of output shown checked; every file block a page shows
//! is the file its commands read; every link points to a file (and heading) of the repository;
//! the command-line reference is the one clap prints.
//!
//! A page's blocks are taken in order, in a fresh directory holding a copy of `examples/`:
//! - ```` ```toml,file=NAME ```` (any language with `file=`): the block is written to `NAME`;
//! - ```` ```console ````: each `$ COMMAND` line (continued by a trailing `\`) is run by `sh`,
//!   with `selftrig` this build's binary (and `cargo run --release --bin selftrig --` read as
//!   `selftrig`); the lines under it are its output (stdout and stderr together), whole,
//!   where a `...` line stands for any lines and `...` in a line for any text; `console,status=N` expects status `N` of the block's
//!   last command, the others 0; `console,feature=sos` runs only in a build with that feature;
//! - ```` ```sh ````: commands that no test can run here (installs, hour-long campaigns, a
//!   cluster): each must be a line that `.ci/run` runs or be listed in [`NOT_RUN`] with why.

use crate::support::{bin, tmpdir, wait_at_most};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// Commands shown in `sh` blocks that no test runs, with the reason.
const NOT_RUN: &[(&str, &str)] = &[
    ("cargo install --path crates/selftrig-cli", "installs the binary the tests run from the build tree"),
    (
        "cargo run --release --example soundness_campaign -p selftrig -- --minutes 60 --seed 7 --out campaign",
        "an hour-long campaign; the test suite runs a fixed-seed slice of its generator",
    ),
    (
        "cargo run --release --example soundness_other_campaign -p selftrig -- --minutes 20 --seed 7",
        "a 20-minute campaign; the test suite runs a fixed-seed slice",
    ),
    ("cargo build -p selftrig-cli", "a build (the tests run on one)"),
    ("cargo run -p selftrig-cli --example fault_campaign -- --minutes 10 --seed 7", "a 10-minute campaign; the test suite runs a fixed-seed slice"),
    (
        "cargo run -p selftrig-cli --example codegen_campaign -- --states 100000 --seed 7",
        "a campaign of gcc and cargo builds; the test suite runs a fixed-seed slice",
    ),
    ("cargo install cargo-fuzz", "needs the network and a nightly toolchain"),
    ("fuzz/run.sh scenario 3600     # seconds; or: fuzz/run.sh expr 600", "libFuzzer on a nightly toolchain, for an hour"),
    ("sbatch job.sh", "needs a Slurm cluster; the job's commands are run by this test"),
    ("cargo bench -p selftrig", "benchmarks are measured, not tested"),
    ("cargo bench -p selftrig --bench certify", "benchmarks are measured, not tested"),
    ("cargo bench -p selftrig --bench sweep", "benchmarks are measured, not tested"),
    ("crates/selftrig-cli/benches/certify_scaling.sh", "benchmarks are measured, not tested; about ten minutes"),
    ("python crates/selftrig-py/benches/dask_sweep.py --sweep", "a benchmark of several minutes"),
    ("mdbook serve docs --open", "a local web server"),
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// README.md and every page of the book, relative to the repository's root.
fn pages() -> Vec<PathBuf> {
    let mut v = vec![PathBuf::from("README.md")];
    let mut stack = vec![root().join("docs/src")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                v.push(p.strip_prefix(root()).unwrap().to_path_buf());
            }
        }
    }
    v.sort();
    v
}

/// A fenced block: its language, its `key=value` attributes, its lines and its first line's number.
struct Block {
    lang: String,
    attrs: Vec<(String, String)>,
    lines: Vec<String>,
    line: usize,
}

impl Block {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }
}

fn blocks(text: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    for (i, l) in text.lines().enumerate() {
        let fence = l.trim_start().strip_prefix("```");
        match (open.take(), fence) {
            (None, Some(info)) => {
                let mut parts = info.split(',').map(str::trim);
                let lang = parts.next().unwrap_or("").to_string();
                let attrs = parts.filter_map(|p| p.split_once('=')).map(|(k, v)| (k.to_string(), v.to_string())).collect();
                open = Some(Block { lang, attrs, lines: Vec::new(), line: i + 1 });
            }
            (Some(b), Some(_)) => out.push(b),
            (Some(mut b), None) => {
                b.lines.push(l.to_string());
                open = Some(b);
            }
            (None, None) => {}
        }
    }
    out
}

/// A command of a `console` block and the output lines shown under it.
struct Shown {
    command: String,
    output: Vec<String>,
}

fn commands(b: &Block) -> Vec<Shown> {
    let mut out: Vec<Shown> = Vec::new();
    let mut continued = false;
    for l in &b.lines {
        if continued {
            let c = out.last_mut().unwrap();
            c.command.push('\n');
            c.command.push_str(l);
        } else if let Some(c) = l.strip_prefix("$ ") {
            out.push(Shown { command: c.to_string(), output: Vec::new() });
        } else {
            out.last_mut().unwrap_or_else(|| panic!("line {}: output before any `$ ` command", b.line)).output.push(l.trim_end().to_string());
        }
        continued = l.ends_with('\\');
    }
    out
}

/// Whether `actual` is `shown`, where a `...` line of `shown` stands for any lines.
fn matches(shown: &[String], actual: &[&str]) -> bool {
    match shown.split_first() {
        None => actual.is_empty(),
        Some((s, rest)) if s == "..." => (0..=actual.len()).any(|k| matches(rest, &actual[k..])),
        Some((s, rest)) => actual.first().is_some_and(|a| same_line(s, a)) && matches(rest, &actual[1..]),
    }
}

/// Whether the output line `actual` is the line `shown`, where a `...` inside `shown` stands
/// for any text (a time, say).
fn same_line(shown: &str, actual: &str) -> bool {
    let actual = actual.trim_end();
    let mut pieces = shown.split("...");
    let first = pieces.next().unwrap_or("");
    let Some(mut rest) = actual.strip_prefix(first) else { return false };
    let pieces: Vec<&str> = pieces.collect();
    for (i, p) in pieces.iter().enumerate() {
        if i + 1 == pieces.len() {
            return rest.ends_with(p);
        }
        match rest.find(p) {
            Some(k) => rest = &rest[k + p.len()..],
            None => return false,
        }
    }
    rest.is_empty()
}

/// Runs `command` by `sh` in `dir` with this build's `selftrig` first on the path; its status
/// and output.
fn run(command: &str, dir: &Path) -> (i32, String) {
    let command = command.replace("cargo run --release --bin selftrig --", "selftrig");
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_selftrig"));
    let path = format!("{}:{}", exe.parent().unwrap().display(), std::env::var("PATH").unwrap_or_default());
    let log = dir.join(".selftrig-docs-output");
    let file = std::fs::File::create(&log).unwrap();
    let child = Command::new("sh")
        .arg("-c")
        .arg(&command)
        .current_dir(dir)
        .env("PATH", path)
        .env("OPENBLAS_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(file.try_clone().unwrap())
        .stderr(file)
        .spawn()
        .unwrap();
    let out = wait_at_most(child, Duration::from_secs(300)).unwrap_or_else(|| panic!("`{command}` ran for more than 300 s"));
    (out.status.code().unwrap_or(-1), std::fs::read_to_string(&log).unwrap())
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let t = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &t);
        } else {
            std::fs::copy(&p, &t).unwrap();
        }
    }
}

/// The lines of `.ci/run` (trimmed): a command shown that CI runs is tested there.
fn ci_lines() -> Vec<String> {
    std::fs::read_to_string(root().join(".ci/run")).unwrap().lines().map(|l| l.trim().to_string()).collect()
}

fn check_console(page: &Path, b: &Block, dir: &Path) {
    let shown = commands(b);
    let status: i32 = b.attr("status").map_or(0, |s| s.parse().unwrap());
    for (i, c) in shown.iter().enumerate() {
        let want = if i + 1 == shown.len() { status } else { 0 };
        let (code, output) = run(&c.command, dir);
        let lines: Vec<&str> = output.lines().collect();
        assert_eq!(code, want, "{}:{}: `{}` exited with {code}, the page expects {want}; it printed:\n{output}", page.display(), b.line, c.command);
        assert!(
            matches(&c.output, &lines),
            "{}:{}: `{}` printed\n{output}\nwhich is not what the page shows:\n{}",
            page.display(),
            b.line,
            c.command,
            c.output.join("\n")
        );
    }
}

fn check_sh(page: &Path, b: &Block, ci: &[String]) {
    for l in b.lines.iter().map(|l| l.trim()).filter(|l| !l.is_empty() && !l.starts_with('#')) {
        let listed = NOT_RUN.iter().any(|(c, _)| *c == l);
        assert!(
            listed || ci.iter().any(|c| c == l),
            "{}:{}: `{l}` is shown but neither run by .ci/run nor listed in NOT_RUN with a reason",
            page.display(),
            b.line
        );
    }
}

/// Whether this build has the cargo feature `f` (a block marked `console,feature=sos` runs
/// only in the build that has it: `.ci/run` tests both).
fn built_with(f: &str) -> bool {
    match f {
        "sos" => cfg!(feature = "sos"),
        other => panic!("a block asks for the unknown feature `{other}`"),
    }
}

/// Runs the blocks of one page in a fresh directory; the number of commands run.
fn check_page(page: &Path, ci: &[String]) -> usize {
    let text = std::fs::read_to_string(root().join(page)).unwrap();
    let dir = tmpdir(&page.to_string_lossy().replace(['/', '.'], "-"));
    copy_dir(&root().join("examples"), &dir.join("examples"));
    let mut ran = 0;
    for b in blocks(&text) {
        if let Some(name) = b.attr("file") {
            std::fs::write(dir.join(name), b.lines.join("\n") + "\n").unwrap();
        } else if b.lang == "console" && b.attr("feature").is_some_and(|f| !built_with(f)) {
            continue;
        } else if b.lang == "console" {
            check_console(page, &b, &dir);
            ran += commands(&b).len();
        } else if b.lang == "sh" {
            check_sh(page, &b, ci);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    ran
}

#[test]
fn every_command_shown_runs_as_shown() {
    let ci = ci_lines();
    let ran: usize = pages().iter().map(|p| check_page(p, &ci)).sum();
    assert!(ran >= 20, "only {ran} commands found in the README and the book");
}

/// mdBook's id of a heading: lower case, letters, digits, `-` and `_` kept, spaces to `-`.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            c if c.is_whitespace() => Some('-'),
            _ => None,
        })
        .collect()
}

/// The ids of the headings of a page (outside code blocks).
fn anchors(text: &str) -> BTreeSet<String> {
    let mut fenced = false;
    let mut out = BTreeSet::new();
    for l in text.lines() {
        fenced ^= l.trim_start().starts_with("```");
        if let (false, Some(h)) = (fenced, l.strip_prefix('#')) {
            out.insert(anchor(h.trim_start_matches('#')));
        }
    }
    out
}

/// The targets of the Markdown links and images of a page, outside code.
fn links(text: &str) -> Vec<String> {
    let mut fenced = false;
    let mut out = Vec::new();
    for l in text.lines() {
        fenced ^= l.trim_start().starts_with("```");
        if fenced {
            continue;
        }
        let mut rest = l;
        while let Some(i) = rest.find("](") {
            let tail = &rest[i + 2..];
            let end = tail.find(')').unwrap_or(tail.len());
            out.push(tail[..end].to_string());
            rest = &tail[end..];
        }
    }
    out
}

#[test]
fn every_link_points_into_the_repository() {
    for page in pages() {
        let text = std::fs::read_to_string(root().join(&page)).unwrap();
        for target in links(&text) {
            if target.starts_with("http://") || target.starts_with("https://") {
                continue;
            }
            let (file, frag) = target.split_once('#').unwrap_or((&target, ""));
            let path = if file.is_empty() { root().join(&page) } else { root().join(page.parent().unwrap()).join(file) };
            assert!(path.exists(), "{}: the link `{target}` points to no file", page.display());
            if !frag.is_empty() && path.extension().is_some_and(|x| x == "md") {
                let heads = anchors(&std::fs::read_to_string(&path).unwrap());
                assert!(heads.contains(frag), "{}: the link `{target}` names no heading of {}", page.display(), path.display());
            }
        }
    }
}

/// The repository paths (`crates/...`, `docs/...`, `examples/...`, `fuzz/...`) a text names.
fn paths_named(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (i, _) in text.match_indices('/') {
        let start = text[..i].rfind(|c: char| !(c.is_ascii_alphanumeric() || "_.-".contains(c))).map_or(0, |k| k + 1);
        let before = text[..start].chars().next_back();
        if !["crates", "docs", "examples", "fuzz"].contains(&&text[start..i]) || before.is_some_and(|c| c == '/' || c == '.' || c.is_alphanumeric()) {
            continue;
        }
        let len = text[i..].find(|c: char| !(c.is_ascii_alphanumeric() || "_./-".contains(c))).unwrap_or(text.len() - i);
        out.push(text[start..i + len].trim_end_matches(['.', '/', '-']).to_string());
    }
    out
}

/// The test sources of every crate: their comments name files too.
fn test_sources() -> Vec<PathBuf> {
    let mut v = Vec::new();
    let mut stack: Vec<PathBuf> = std::fs::read_dir(root().join("crates")).unwrap().map(|e| e.unwrap().path().join("tests")).filter(|p| p.is_dir()).collect();
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs" || x == "py") {
                v.push(p.strip_prefix(root()).unwrap().to_path_buf());
            }
        }
    }
    v
}

#[test]
fn every_file_named_is_in_the_repository() {
    let mut missing = Vec::new();
    for file in pages().into_iter().chain(test_sources()) {
        let text = std::fs::read_to_string(root().join(&file)).unwrap();
        for p in paths_named(&text) {
            let wildcard = p.contains("TARGET") || p.contains("FILE") || p.ends_with("/artifacts");
            if !wildcard && !root().join(&p).exists() {
                missing.push(format!("{}: {p}", file.display()));
            }
        }
    }
    assert!(missing.is_empty(), "files named that the repository does not hold:\n{}", missing.join("\n"));
}

/// The command-line reference as clap prints it: `selftrig --help` and each command's help.
fn cli_reference() -> String {
    let help = |args: &[&str]| String::from_utf8(bin().args(args).output().unwrap().stdout).unwrap();
    let top = help(&["--help"]);
    let mut md = String::from(
        "# Command-line reference\n\n<!-- Generated from the program's own help by the test `docs::the_cli_reference_is_clap_s`; \
         rerun it with SELFTRIG_BLESS=1 to rewrite this page. -->\n\n",
    );
    md += &format!("```console\n$ selftrig --help\n{}```\n", top);
    let names = top.lines().skip_while(|l| !l.starts_with("Commands:")).skip(1).take_while(|l| l.starts_with("  ")).filter_map(|l| l.split_whitespace().next());
    for name in names.filter(|n| *n != "help") {
        md += &format!("\n## `selftrig {name}`\n\n```console\n$ selftrig {name} --help\n{}```\n", help(&[name, "--help"]));
    }
    md
}

/// Asserts that the page `path` (from the repository's root) is `now`, what the program gives;
/// with `SELFTRIG_BLESS` set, writes it first.
fn generated(path: &str, now: &str) {
    let file = root().join(path);
    if std::env::var_os("SELFTRIG_BLESS").is_some() {
        std::fs::write(&file, now).unwrap();
    }
    let page = std::fs::read_to_string(&file).unwrap_or_default();
    assert!(page == now, "{path} differs from what the program gives: rerun this test with SELFTRIG_BLESS=1");
}

#[test]
fn the_cli_reference_is_clap_s() {
    generated("docs/src/reference/cli.md", &cli_reference());
}

/// The documents the JSON reference lists: a title, the command (run in a directory holding
/// `examples/` and the linear PETC loop of the traffic page as `loop.toml`) and the page that
/// explains the fields.
const JSON_DOCUMENTS: &[(&str, &str, &str)] = &[
    ("`run --format json` (over a network)", "run examples/rigid-body-network.toml --format json", "output.md"),
    ("`design --format json`", "design examples/rigid-body-robustness.toml --radius 1.5 --format json", "../guides/design.md"),
    ("`design --global --format json`", "design examples/rigid-body.toml --global --radius-max 2 --grid 2 --delta 2.8 --format json", "../guides/design.md"),
    ("`tune --format json`", "tune examples/rigid-body.toml --delta 2.8 --h-max 0.2 --radius 1 --format json", "../guides/design.md"),
    ("`verify --format json`", "verify examples/rigid-body-robustness.toml --samples 2 --paths 1 --format json", "../guides/design.md"),
    ("`certify --format json`", "certify examples/rigid-body-robustness.toml --radius 1.5 --format json", "../guides/certify.md"),
    (
        "`certify --timing --format json`",
        "certify examples/rigid-body-robustness.toml --timing --radius 1.5 --bisections 3 --strategy 'robust self-triggered' --format json",
        "../guides/certify.md",
    ),
    (
        "`certify --timing --grid --format json` (on a box)",
        "certify examples/rigid-body-robustness.toml --timing --lower=-1,-1,-1 --upper=1,1,1 --grid 2,2,2 --strategy 'robust self-triggered' --format json",
        "../guides/certify.md",
    ),
    ("`traffic --format json` (PETC on a linear loop)", "traffic loop.toml --strategy petc --format json", "../guides/traffic.md"),
    (
        "`traffic --kind timing --format json`",
        "traffic examples/girard.toml --strategy tabuada --kind timing --radius 10 --bisections 2 --format json",
        "../guides/traffic.md",
    ),
];

/// The JSON type of a value, as the reference names it.
fn json_type(v: &serde_json::Value) -> &'static str {
    match v {
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "bool",
        serde_json::Value::Number(_) => "number",
        serde_json::Value::String(_) => "string",
        serde_json::Value::Array(_) => "array",
        serde_json::Value::Object(_) => "object",
    }
}

/// Every key path of a document (`a.b[].c`) with the types it takes and a first example.
fn key_paths(v: &serde_json::Value, path: &str, out: &mut std::collections::BTreeMap<String, (BTreeSet<&'static str>, String)>) {
    if !path.is_empty() {
        let e = out.entry(path.to_string()).or_default();
        e.0.insert(json_type(v));
        // A time taken is shown as its type alone: it differs from run to run.
        let timed = path.ends_with("seconds") || path.ends_with("time") || path.ends_with("elapsed");
        if e.1.is_empty() && !timed && !matches!(v, serde_json::Value::Null | serde_json::Value::Array(_) | serde_json::Value::Object(_)) {
            let shown = v.to_string().replace('|', "\\|");
            e.1 = if shown.chars().count() > 40 { format!("{}…", shown.chars().take(40).collect::<String>()) } else { shown };
        }
    }
    match v {
        serde_json::Value::Object(m) => m.iter().for_each(|(k, x)| key_paths(x, &if path.is_empty() { k.clone() } else { format!("{path}.{k}") }, out)),
        serde_json::Value::Array(a) => a.iter().for_each(|x| key_paths(x, &format!("{path}[]"), out)),
        _ => {}
    }
}

/// The JSON reference: the key paths of each document the program prints.
fn json_reference() -> String {
    let dir = tmpdir("json-reference");
    copy_dir(&root().join("examples"), &dir.join("examples"));
    let traffic = std::fs::read_to_string(root().join("docs/src/guides/traffic.md")).unwrap();
    let lp = blocks(&traffic).into_iter().find(|b| b.attr("file") == Some("loop.toml")).expect("the traffic page shows loop.toml");
    std::fs::write(dir.join("loop.toml"), lp.lines.join("\n") + "\n").unwrap();
    let mut md = String::from(
        "# JSON documents\n\n<!-- Generated from the program's output by the test `docs::the_json_reference_is_the_program_s`; \
         rerun it with SELFTRIG_BLESS=1 to rewrite this page. -->\n\nEvery key path of each JSON document the program prints \
         (`a[].b`: the key `b` of each element of the array `a`), the types it takes and a first value, from the command shown. \
         What the fields mean is on the page linked with each document.\n",
    );
    for (title, command, page) in JSON_DOCUMENTS {
        let (_, out) = run(&format!("selftrig {command} 2>/dev/null"), &dir);
        let doc: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("`selftrig {command}`: {e}"));
        let mut keys = std::collections::BTreeMap::new();
        key_paths(&doc, "", &mut keys);
        md += &format!("\n## {title}\n\n`selftrig {command}` ([fields explained]({page}))\n\n| key | type | example |\n| --- | --- | --- |\n");
        for (k, (types, example)) in keys {
            md += &format!(
                "| `{k}` | {} | {} |\n",
                types.into_iter().collect::<Vec<_>>().join(" or "),
                if example.is_empty() { String::new() } else { format!("`{example}`") }
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    md
}

#[test]
fn the_json_reference_is_the_program_s() {
    generated("docs/src/reference/json.md", &json_reference());
}

#[test]
fn the_paper_tables_are_reproduce_s() {
    let dir = tmpdir("reproduce");
    let o = bin().args(["reproduce", "--out"]).arg(dir.join("out")).output().unwrap();
    assert!(o.status.success(), "selftrig reproduce: {}", String::from_utf8_lossy(&o.stderr));
    for table in ["table1.md", "table2.md"] {
        generated(&format!("docs/src/explanation/{table}"), &std::fs::read_to_string(dir.join("out").join(table)).unwrap());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn paths_are_read_from_text() {
    assert_eq!(
        paths_named("see `crates/selftrig/src/lib.rs`. And docs/src/SUMMARY.md, not github.com/docs/b or rust-fuzz/x"),
        ["crates/selftrig/src/lib.rs", "docs/src/SUMMARY.md"]
    );
}

#[test]
fn output_is_matched_whole_with_ellipses() {
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    assert!(matches(&s(&["a", "...", "d"]), &["a", "b", "c", "d"]));
    assert!(matches(&s(&["a", "..."]), &["a"]));
    assert!(!matches(&s(&["a", "d"]), &["a", "b", "d"]));
    assert!(!matches(&s(&["a"]), &["a", "b"]));
    assert!(!matches(&s(&["b", "..."]), &["a", "b"]));
    assert!(matches(&s(&["140 boxes in ... s, ratio 0.9"]), &["140 boxes in 0.01 s, ratio 0.9"]));
    assert!(!matches(&s(&["140 boxes in ... s, ratio 0.8"]), &["140 boxes in 0.01 s, ratio 0.9"]));
    assert!(!matches(&s(&["141 boxes in ..."]), &["140 boxes in 0.01 s"]));
}
