//! The `region-table` strategy: its table type (JSON forms, checks, rule strings), the lookup
//! against a brute-force scan, runs whose every interval is the `tau_lo` of the box of `x_k`
//! (and the fallback outside, counted), every refusal at its key and position, and the
//! reports that show the fallback count only for this kind.

use selftrig::batch::{run_all, BatchOptions};
use selftrig::report::{json_document, runs_csv, summarize, summary_csv, table};
use selftrig::scenario::{from_str, load, Problem, ScenarioError, StrategyKind};
use selftrig::seeded::SplitMix64;
use selftrig::sim::{SampleRecorder, Status};
use selftrig::strategy::region::{parse_rule, rule_text, Region, RegionIndex, RegionTable, TableError, MAX_REGIONS};
use selftrig::strategy::{EventRule, SelfTrigger, Strategy};
use std::path::PathBuf;

// ---------------------------------------------------------------- helpers

/// A uniform number in `[0, 1)`.
fn unit(rng: &mut SplitMix64) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// An integer in `0..n`.
fn below(rng: &mut SplitMix64, n: u64) -> u64 {
    rng.next_u64() % n
}

fn region(lower: &[f64], upper: &[f64], tau_lo: f64) -> Region {
    Region { lower: lower.to_vec(), upper: upper.to_vec(), tau_lo, tau_hi: None }
}

/// The reference: scan every box, take the largest `tau_lo` of those that hold `x` (closed),
/// the first listed among equal ones.
fn brute(t: &RegionTable, x: &[f64]) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for (i, r) in t.regions.iter().enumerate() {
        let inside = (0..x.len()).all(|a| r.lower[a] <= x[a] && x[a] <= r.upper[a]);
        let better = match best {
            None => true,
            Some((_, b)) => r.tau_lo > b,
        };
        if inside && better {
            best = Some((i, r.tau_lo));
        }
    }
    best
}

/// A fresh directory under the system's temporary directory.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("selftrig-region-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The 1-based line and column of the first `marker` in `text` (columns in characters).
fn position(text: &str, marker: &str) -> (usize, usize) {
    let at = text.find(marker).unwrap_or_else(|| panic!("`{marker}` not in the text"));
    let before = &text[..at];
    (before.matches('\n').count() + 1, before.rsplit('\n').next().unwrap().chars().count() + 1)
}

/// A one-state linear plant `x' = a x + b u`, `u = -k x`, with the given strategy tables.
fn linear(strategies: &str) -> String {
    format!(
        "name = \"lin\"\n\
         [model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"a*x + b*u\"]\n\
         [model.parameters.a]\nnominal = 1.0\n\
         [model.parameters.b]\nnominal = 1.0\n\
         [model.parameters.k]\nnominal = 3.0\n\
         [controller]\nlaw = [\"-k*x\"]\n\
         [simulation]\nhorizon = 2.0\n\
         [initial_conditions]\npoints = [[2.0], [1.0], [-0.3], [5.0], [0.25]]\n\
         {strategies}"
    )
}

const BOXES: &str = "[[strategy]]\nname = \"table\"\nkind = \"region-table\"\n\
    regions = [\n\
      { lower = [0.5], upper = [1.0], tau_lo = 0.05 },\n\
      { lower = [1.0], upper = [3.0], tau_lo = 0.02, tau_hi = 0.3 },\n\
      { lower = [-1.0], upper = [0.0], tau_lo = 0.1 },\n\
    ]\n\
    rule = \"|x_k - x| <= 0.2\"\n\
    fallback = \"0.01/(1 + r)\"\n";

fn problem(text: &str) -> Problem {
    from_str(text, "lin.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn refused(text: &str) -> ScenarioError {
    match from_str(text, "lin.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

// ---------------------------------------------------------------- lookup

/// Random overlapping boxes on an integer lattice (so that points land exactly on faces and
/// corners), in 1 to 4 dimensions, tables of 1 to 300 boxes (more than a leaf, so the tree
/// has levels): the index finds exactly what the scan finds, at lattice points (faces,
/// corners, inside, outside), at random points, and at every box's corners.
#[test]
fn lookup_matches_a_brute_force_scan() {
    let mut rng = SplitMix64(2024);
    for case in 0..120 {
        let dim = 1 + (case % 4);
        let n = 1 + below(&mut rng, 300) as usize;
        let mut regions = Vec::new();
        for _ in 0..n {
            let (mut lo, mut hi) = (Vec::new(), Vec::new());
            for _ in 0..dim {
                let a = below(&mut rng, 12) as f64 - 6.0;
                let w = below(&mut rng, 4) as f64; // width 0: a flat box, still closed
                lo.push(a);
                hi.push(a + w);
            }
            // Few distinct tau_lo, so that ties occur.
            regions.push(region(&lo, &hi, 0.01 * (1 + below(&mut rng, 5)) as f64));
        }
        let t = RegionTable { rule: String::new(), regions };
        let ix = RegionIndex::new(&t, dim).unwrap();
        assert_eq!(ix.len(), n);
        let mut points: Vec<Vec<f64>> = Vec::new();
        for _ in 0..400 {
            points.push((0..dim).map(|_| below(&mut rng, 20) as f64 - 8.0).collect());
            points.push((0..dim).map(|_| 20.0 * unit(&mut rng) - 10.0).collect());
        }
        for r in &t.regions {
            let corner: Vec<f64> = (0..dim).map(|a| if below(&mut rng, 2) == 0 { r.lower[a] } else { r.upper[a] }).collect();
            points.push(corner);
        }
        points.push(vec![f64::NAN; dim]);
        for x in &points {
            assert_eq!(ix.lookup(x), brute(&t, x), "case {case}, dim {dim}, x = {x:?}");
        }
        let (lo, hi) = ix.bounds();
        for a in 0..dim {
            assert_eq!(lo[a], t.regions.iter().map(|r| r.lower[a]).fold(f64::INFINITY, f64::min));
            assert_eq!(hi[a], t.regions.iter().map(|r| r.upper[a]).fold(f64::NEG_INFINITY, f64::max));
        }
    }
}

/// A grid partition of 100,000 boxes in the plane (the size of a `certify --timing` table):
/// built at once (in `O(n log n)`), and on its shared faces and corners the largest `tau_lo`
/// of the two or four cells around, as the scan says.
#[test]
fn a_partition_of_a_hundred_thousand_boxes() {
    let (nx, ny) = (400usize, 250usize);
    let tau = |i: usize, j: usize| 1e-3 * (1 + (i * 7 + j * 13) % 17) as f64;
    let mut regions = Vec::with_capacity(nx * ny);
    for i in 0..nx {
        for j in 0..ny {
            let (x0, y0) = (-1.0 + 2.0 * i as f64 / nx as f64, -1.0 + 2.0 * j as f64 / ny as f64);
            let (x1, y1) = (-1.0 + 2.0 * (i + 1) as f64 / nx as f64, -1.0 + 2.0 * (j + 1) as f64 / ny as f64);
            regions.push(region(&[x0, y0], &[x1, y1], tau(i, j)));
        }
    }
    let t = RegionTable { rule: "|x_k - x| <= 0.1".into(), regions };
    let ix = RegionIndex::new(&t, 2).unwrap();
    assert_eq!(ix.len(), 100_000);
    let mut rng = SplitMix64(7);
    for _ in 0..150 {
        let (i, j) = (below(&mut rng, nx as u64) as usize, below(&mut rng, ny as u64) as usize);
        let r = &t.regions[i * ny + j];
        let inside = [0.5 * (r.lower[0] + r.upper[0]), 0.5 * (r.lower[1] + r.upper[1])];
        assert_eq!(ix.lookup(&inside), Some((i * ny + j, tau(i, j))));
        for x in [r.lower.clone(), r.upper.clone(), vec![r.lower[0], inside[1]], vec![inside[0], r.upper[1]]] {
            assert_eq!(ix.lookup(&x), brute(&t, &x), "x = {x:?}");
        }
    }
    assert_eq!(ix.lookup(&[1.0 + 1e-12, 0.0]), None);
    assert_eq!(ix.lookup(&[0.0, -1.0 - 1e-12]), None);
    assert_eq!(ix.bounds(), (&[-1.0, -1.0][..], &[1.0, 1.0][..]));
}

// ---------------------------------------------------------------- the table type

#[test]
fn rule_strings_are_the_two_forms_and_read_back() {
    assert!(matches!(parse_rule("|x_k - x| <= 0.0457"), Ok(EventRule::Lebesgue { delta }) if delta == 0.0457));
    assert!(matches!(parse_rule("|x_k - x| <= 0.079 |x|"), Ok(EventRule::Relative { c }) if c == 0.079));
    assert!(matches!(parse_rule(" |x_k-x|<=2.8e-1|x| "), Ok(EventRule::Relative { c }) if c == 0.28));
    for bad in [
        "lebesgue 0.0457",
        "relative 0.079",
        "|x_k - x| < 0.1",
        "|x - x_k| <= 0.1",
        "|x_k - x| <= 0",
        "|x_k - x| <= -0.1",
        "|x_k - x| <= inf",
        "|x_k - x| <= NaN",
        "|x_k - x| <= 1e400",
        "|x_k - x| <= 0.1 * |x|",
        "|x_k - x| <= |x|",
        "|x_k - x| <= 0.1 |x| + 0.2",
        "",
    ] {
        let e = parse_rule(bad).expect_err(bad);
        assert!(e.to_string().contains("is not `|x_k - x| <= D` or `|x_k - x| <= C |x|`"), "{e}");
    }
    for v in [0.0457, 0.079, 1.0 / 3.0, 1e-300, 2.5e7] {
        for rule in [EventRule::Lebesgue { delta: v }, EventRule::Relative { c: v }] {
            let text = rule_text(&rule).unwrap();
            match (parse_rule(&text).unwrap(), rule) {
                (EventRule::Lebesgue { delta: a }, EventRule::Lebesgue { delta: b }) | (EventRule::Relative { c: a }, EventRule::Relative { c: b }) => {
                    assert_eq!(a.to_bits(), b.to_bits(), "{text}")
                }
                (a, b) => panic!("{text}: {a:?} vs {b:?}"),
            }
        }
    }
}

/// The bare object and a `certify --timing --format json` document read to the same table;
/// it is written back (`tau_hi` as `null`) to the same text.
#[test]
fn json_forms_read_and_write_back() {
    let bare = r#"{"rule": "|x_k - x| <= 0.05", "regions": [
        {"lower": [-1, -1], "upper": [0, 1], "tau_lo": 0.01, "tau_hi": 0.2},
        {"lower": [0, -1], "upper": [1, 1], "tau_lo": 0.02, "tau_hi": null},
        {"lower": [1, -1], "upper": [2, 1], "tau_lo": 0.03}]}"#;
    let t = RegionTable::from_json(bare).unwrap();
    assert_eq!(t.rule, "|x_k - x| <= 0.05");
    assert_eq!(t.regions.len(), 3);
    assert_eq!((t.regions[0].tau_hi, t.regions[1].tau_hi, t.regions[2].tau_hi), (Some(0.2), None, None));
    assert_eq!(t.regions[1].lower, vec![0.0, -1.0]);
    let doc = format!(r#"{{"scenario": "s", "radius": 1.5, "strategies": [{{"name": "a"}}], "timing": {bare}}}"#);
    assert_eq!(RegionTable::from_json(&doc).unwrap(), t);
    let text = serde_json::to_string(&t).unwrap();
    assert!(text.contains(r#""tau_hi":null"#), "{text}");
    assert_eq!(RegionTable::from_json(&text).unwrap(), t);
    t.check(2).unwrap();
    assert!(matches!(t.claim(), Ok(Some(EventRule::Lebesgue { delta })) if delta == 0.05));
}

#[test]
fn json_that_is_not_a_table_is_refused_with_its_position() {
    let msg = |text: &str| RegionTable::from_json(text).unwrap_err().to_string();
    assert!(msg("{\"rule\": \"\", \"regions\": [}").starts_with("line 1 column "), "{}", msg("{\"rule\": \"\", \"regions\": [}"));
    assert!(msg("{\"regions\": []}").contains("missing field `rule`"));
    assert!(msg("{\"rule\": \"\"}").contains("missing field `regions`"));
    assert!(msg("{\"rule\": \"\", \"regions\": [], \"extra\": 1}").contains("unknown key `extra`"));
    assert!(msg("{\"timing\": {\"rule\": \"\", \"regions\": []}, \"rule\": \"\"}").contains("both a `timing` object"));
    assert!(msg("{\"timing\": {\"rule\": \"\", \"regions\": [], \"x\": 1}}").contains("unknown field `x`"));
    assert!(msg("{\"rule\": \"\", \"regions\": [{\"lower\": [0], \"upper\": [1]}]}").contains("missing field `tau_lo`"));
    assert!(msg("{\"rule\": \"\", \"regions\": [{\"lower\": [0], \"upper\": [1e999], \"tau_lo\": 1}]}").contains("out of range"));
    assert!(msg("[1, 2]").contains("line 1 column"));
    assert!(msg("{\"rule\": \"\", \"regions\": []} trailing").contains("trailing"));
    let e = RegionTable::from_json("{\"rule\": \"\",\n  \"regions\": 3}").unwrap_err();
    assert!(matches!(e, TableError::Json { line: 2, .. }), "{e:?}");
}

/// More than [`MAX_REGIONS`] boxes are refused while they are read.
#[test]
fn more_boxes_than_the_limit_are_refused() {
    let one = "{\"lower\":[0],\"upper\":[1],\"tau_lo\":1},";
    let mut text = String::with_capacity(40 * (MAX_REGIONS + 1) + 40);
    text.push_str("{\"rule\":\"\",\"regions\":[");
    for _ in 0..=MAX_REGIONS {
        text.push_str(one);
    }
    text.pop();
    text.push_str("]}");
    let e = RegionTable::from_json(&text).unwrap_err().to_string();
    assert!(e.contains("more than 1000000 boxes (the limit)"), "{e}");
}

#[test]
fn table_checks_name_the_box_and_field() {
    let check = |r: Region| RegionTable { rule: String::new(), regions: vec![region(&[0.0], &[1.0], 0.1), r] }.check(1).unwrap_err();
    let cases: Vec<(Region, &str, &str)> = vec![
        (region(&[0.0, 0.0], &[1.0, 1.0], 0.1), "lower", "regions[1].lower has 2 components, the model has 1 states"),
        (region(&[0.0], &[1.0, 2.0], 0.1), "upper", "regions[1].upper has 2 components"),
        (region(&[f64::NAN], &[1.0], 0.1), "lower", "regions[1].lower[0] is NaN, not a finite number"),
        (region(&[0.0], &[f64::INFINITY], 0.1), "upper", "regions[1].upper[0] is inf"),
        (region(&[2.0], &[1.0], 0.1), "lower", "regions[1]: lower[0] = 2 is above upper[0] = 1"),
        (region(&[0.0], &[1.0], 0.0), "tau_lo", "regions[1].tau_lo = 0: it must be a positive finite interval"),
        (region(&[0.0], &[1.0], -1.0), "tau_lo", "tau_lo = -1"),
        (region(&[0.0], &[1.0], f64::INFINITY), "tau_lo", "tau_lo = inf"),
        (region(&[0.0], &[1.0], f64::NAN), "tau_lo", "tau_lo = NaN"),
        (Region { tau_hi: Some(0.05), ..region(&[0.0], &[1.0], 0.1) }, "tau_hi", "regions[1].tau_hi = 0.05: it must be finite and at least tau_lo = 0.1"),
        (Region { tau_hi: Some(f64::INFINITY), ..region(&[0.0], &[1.0], 0.1) }, "tau_hi", "tau_hi = inf"),
    ];
    for (r, field, msg) in cases {
        let e = check(r);
        assert_eq!(e.location(), Some((1, field)), "{e}");
        assert!(e.to_string().contains(msg), "{e} / {msg}");
    }
    assert_eq!(RegionTable { rule: String::new(), regions: Vec::new() }.check(1), Err(TableError::Empty));
    assert!(RegionIndex::new(&RegionTable { rule: String::new(), regions: Vec::new() }, 1).is_err());
    // Flat boxes (lower = upper) are boxes.
    RegionTable { rule: String::new(), regions: vec![region(&[1.0], &[1.0], 0.1)] }.check(1).unwrap();
}

// ---------------------------------------------------------------- runs

/// On `x' = a x + b u`: every interval is exactly the `tau_lo` of the box that holds `x_k`
/// (the largest on a shared face: `x_0 = 1` lies in two boxes, 0.05 beats 0.02), and the
/// fallback `0.01/(1 + r)` exactly outside the table, each such update counted.
#[test]
fn every_interval_is_the_tau_lo_of_the_box_of_x_k() {
    let p = problem(&linear(BOXES));
    let s = &p.strategies[0];
    assert_eq!(s.kind, StrategyKind::RegionTable);
    assert!(matches!(s.implements, Some(EventRule::Lebesgue { delta }) if delta == 0.2));
    let Strategy::SelfTriggered(SelfTrigger::RegionTable(trigger)) = &s.strategy else { panic!("{:?}", s.strategy) };
    let t = trigger.table.clone();
    let want = |x: &[f64]| match brute(&t, x) {
        Some((_, tau)) => (tau, false),
        None => (0.01 / (1.0 + x[0].abs()), true),
    };
    let sim = p.simulator();
    let mut fallbacks_seen = 0;
    for (ic, x0) in p.initial_conditions.iter().enumerate() {
        let mut rec = SampleRecorder::default();
        let r = sim.run(&s.strategy, x0, &mut rec);
        assert_eq!(r.status, Status::Ok, "ic {ic}");
        let mut fell = 0;
        for (k, w) in rec.samples.iter().enumerate() {
            let (h, fallback) = want(&w.1);
            fell += u64::from(fallback);
            if let Some(next) = rec.samples.get(k + 1) {
                assert_eq!(next.0, w.0 + h, "ic {ic}, sample {k} at x_k = {:?}", w.1);
            } else {
                assert!(w.0 + h >= p.settings.horizon, "the last interval runs past the horizon");
            }
        }
        assert_eq!(r.fallback_updates, fell, "ic {ic}");
        assert_eq!(r.updates as usize, rec.samples.len());
        fallbacks_seen += fell;
        if ic == 1 {
            assert_eq!(rec.samples[1].0, 0.05, "x_0 = 1 on the shared face: the larger tau_lo");
        }
        if ic == 3 {
            assert_eq!(rec.samples[1].0, 0.01 / 6.0, "x_0 = 5 is outside: the fallback");
        }
    }
    assert!(fallbacks_seen > 5, "the gap (0, 0.5) and |x| > 3 are visited");
    // Every other kind counts no fallback.
    let q = problem(&linear("[[strategy]]\nkind = \"periodic\"\nperiod = 0.01\n"));
    let r = q.simulator().run(&q.strategies[0].strategy, &[2.0], &mut SampleRecorder::default());
    assert_eq!((r.status, r.fallback_updates), (Status::Ok, 0));
}

/// A fallback that is not positive where the run goes ends the run as `failed`, with the
/// sampler's reason (it is checked only at `r = 0` when the file is read).
#[test]
fn a_fallback_that_fails_on_the_way_fails_the_run() {
    let strategy = BOXES.replace("fallback = \"0.01/(1 + r)\"", "fallback = \"0.01*(4 - r)\"");
    let p = problem(&linear(&strategy));
    let r = p.simulator().run(&p.strategies[0].strategy, &[5.0], &mut SampleRecorder::default());
    match r.status {
        Status::Failed { t, reason } => {
            assert_eq!(t, 0.0);
            assert!(reason.contains("the sampler returned the interval -0.01"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(r.fallback_updates, 1);
}

// ---------------------------------------------------------------- files

/// `table = "FILE"` is read relative to the scenario's directory, in both JSON forms; the
/// table's rule becomes the claim; `check` describes the strategy.
#[test]
fn table_files_are_read_relative_to_the_scenario() {
    let dir = temp_dir("files");
    std::fs::create_dir_all(dir.join("tables")).unwrap();
    let table = r#"{"rule": "|x_k - x| <= 0.079 |x|", "regions": [
        {"lower": [0.5], "upper": [1.0], "tau_lo": 0.05, "tau_hi": null},
        {"lower": [1.0], "upper": [3.0], "tau_lo": 0.02, "tau_hi": 0.3}]}"#;
    std::fs::write(dir.join("tables/t.json"), table).unwrap();
    std::fs::write(dir.join("tables/doc.json"), format!("{{\"scenario\": \"lin\", \"timing\": {table}}}")).unwrap();
    let strategies = "[[strategy]]\nname = \"bare\"\nkind = \"region-table\"\ntable = \"tables/t.json\"\nfallback = 0.004\n\
                      [[strategy]]\nname = \"doc\"\nkind = \"region-table\"\ntable = \"tables/doc.json\"\nfallback = \"0.004\"\n";
    std::fs::write(dir.join("s.toml"), linear(strategies)).unwrap();
    let p = load(&dir.join("s.toml")).unwrap_or_else(|e| panic!("{e}"));
    for s in &p.strategies {
        assert!(matches!(s.implements, Some(EventRule::Relative { c }) if c == 0.079), "{}", s.name);
        let Strategy::SelfTriggered(SelfTrigger::RegionTable(t)) = &s.strategy else { panic!() };
        assert_eq!(t.table.regions.len(), 2);
        assert_eq!(t.table.regions[1].tau_hi, Some(0.3));
    }
    let d = p.strategies[0].strategy.describe();
    assert_eq!(d, "region table (tables/t.json): 2 boxes covering [0.5, 3], rule `|x_k - x| <= 0.079 |x|`; outside, fallback h = `0.004`");
    let checked = selftrig::report::describe(&p, &dir.join("s.toml"));
    assert!(checked.contains("    bare [region-table]: region table (tables/t.json): 2 boxes"), "{checked}");
    // `from_str` resolves against the directory part of the name it is given.
    let text = std::fs::read_to_string(dir.join("s.toml")).unwrap();
    assert!(from_str(&text, &dir.join("s.toml").display().to_string()).is_ok());
    let e = from_str(&text, "elsewhere.toml").unwrap_err();
    assert_eq!((e.key.as_str(), e.position), ("strategy[0].table", Some(position(&text, "\"tables/t.json\""))));
    assert!(e.message.starts_with("the table `tables/t.json`: cannot be read:"), "{}", e.message);
    let _ = std::fs::remove_dir_all(&dir);
}

/// What is wrong in a table file is refused at the key `table`, naming the file and what is
/// wrong in it (the box, or the JSON line and column).
#[test]
fn bad_table_files_are_refused_naming_the_file() {
    let dir = temp_dir("bad");
    let cases = [
        ("{\"rule\": \"\", \"regions\": [\n{\"lower\": [0], \"upper\": [1], \"tau_lo\": 0.1,}]}", "line 2 column"),
        ("{\"rule\": \"\", \"regions\": []}", "the table has no box"),
        (
            "{\"rule\": \"\", \"regions\": [{\"lower\": [0, 0], \"upper\": [1, 1], \"tau_lo\": 0.1}]}",
            "regions[0].lower has 2 components, the model has 1 states",
        ),
        (
            "{\"rule\": \"\", \"regions\": [{\"lower\": [0], \"upper\": [1], \"tau_lo\": 0.1}, {\"lower\": [1], \"upper\": [0], \"tau_lo\": 0.1}]}",
            "regions[1]: lower[0] = 1 is above upper[0] = 0",
        ),
        ("{\"rule\": \"\", \"regions\": [{\"lower\": [0], \"upper\": [1], \"tau_lo\": -0.1}]}", "regions[0].tau_lo = -0.1"),
        ("{\"rule\": \"lebesgue 0.1\", \"regions\": [{\"lower\": [0], \"upper\": [1], \"tau_lo\": 0.1}]}", "the rule `lebesgue 0.1` is not"),
    ];
    for (i, (json, msg)) in cases.iter().enumerate() {
        let name = format!("t{i}.json");
        std::fs::write(dir.join(&name), json).unwrap();
        let text = linear(&format!("[[strategy]]\nkind = \"region-table\"\ntable = \"{name}\"\nfallback = 0.01\n"));
        let e = from_str(&text, &dir.join("s.toml").display().to_string()).unwrap_err();
        assert_eq!((e.key.as_str(), e.position), ("strategy[0].table", Some(position(&text, &format!("\"{name}\"")))), "{e}");
        assert!(e.message.contains(&format!("t{i}.json`: ")) && e.message.contains(msg), "{e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------- refusals

/// Every refusal of the scenario keys, at its key and position.
#[test]
fn every_refusal_names_the_key_and_position() {
    let with = |regions: &str, rest: &str| format!("[[strategy]]\nkind = \"region-table\"\n{regions}{rest}");
    let ok_regions = "regions = [{ lower = [0.0], upper = [1.0], tau_lo = 0.1 }]\n";
    // (strategy text, key, marker of the position, part of the message)
    let cases: Vec<(String, &str, &str, &str)> = vec![
        (
            with("regions = [{ lower = [0.0, 1.0], upper = [1.0, 2.0], tau_lo = 0.1 }]\n", "fallback = 0.01\n"),
            "strategy[0].regions[0].lower",
            "[0.0, 1.0]",
            "has 2 components, the model has 1 states",
        ),
        (
            with("regions = [{ lower = [0.0], upper = [1.0], tau_lo = 0.1 }, { lower = [2.5], upper = [2.0], tau_lo = 0.1 }]\n", "fallback = 0.01\n"),
            "strategy[0].regions[1].lower",
            "[2.5]",
            "lower[0] = 2.5 is above upper[0] = 2",
        ),
        (
            with("regions = [{ lower = [0.0], upper = [inf], tau_lo = 0.1 }]\n", "fallback = 0.01\n"),
            "strategy[0].regions[0].upper",
            "[inf]",
            "is inf, not a finite number",
        ),
        (with("regions = [{ lower = [nan], upper = [1.0], tau_lo = 0.1 }]\n", "fallback = 0.01\n"), "strategy[0].regions[0].lower", "[nan]", "is NaN"),
        (
            with("regions = [{ lower = [0.0], upper = [1.0], tau_lo = 0.0 }]\n", "fallback = 0.01\n"),
            "strategy[0].regions[0].tau_lo",
            "0.0 }",
            "must be a positive finite interval",
        ),
        (with("regions = [{ lower = [0.0], upper = [1.0], tau_lo = -2 }]\n", "fallback = 0.01\n"), "strategy[0].regions[0].tau_lo", "-2 }", "tau_lo = -2"),
        (with("regions = [{ lower = [0.0], upper = [1.0], tau_lo = inf }]\n", "fallback = 0.01\n"), "strategy[0].regions[0].tau_lo", "inf }", "tau_lo = inf"),
        (
            with("regions = [{ lower = [0.0], upper = [1.0], tau_lo = 0.1, tau_hi = 0.01 }]\n", "fallback = 0.01\n"),
            "strategy[0].regions[0].tau_hi",
            "0.01 }",
            "at least tau_lo = 0.1",
        ),
        (with("regions = []\n", "fallback = 0.01\n"), "strategy[0].regions", "[]", "has no box"),
        (with(ok_regions, ""), "strategy[0].fallback", "[[strategy]]", "kind `region-table` needs the key `fallback`"),
        (with(ok_regions, "fallback = \"r - 1\"\n"), "strategy[0].fallback", "\"r - 1\"", "is -1 at r = 0 (nominal parameters)"),
        (with(ok_regions, "fallback = \"1/r\"\n"), "strategy[0].fallback", "\"1/r\"", "is inf at r = 0"),
        (with(ok_regions, "fallback = \"k - 3\"\n"), "strategy[0].fallback", "\"k - 3\"", "is 0 at r = 0"),
        (with(ok_regions, "fallback = -0.5\n"), "strategy[0].fallback", "-0.5", "is -0.5 at r = 0"),
        (with(ok_regions, "fallback = \"0.1*y\"\n"), "strategy[0].fallback", "y\"", "the fallback may use: r, a, b, k"),
        (with(ok_regions, "table = \"t.json\"\nfallback = 0.01\n"), "strategy[0].regions", "[{ lower", "give `table` or `regions`, not both"),
        (with("", "fallback = 0.01\n"), "strategy[0]", "[[strategy]]", "needs `table = \"FILE\"`"),
        (
            with(ok_regions, "rule = \"relative 0.079\"\nfallback = 0.01\n"),
            "strategy[0].rule",
            "\"relative 0.079\"",
            "is not `|x_k - x| <= D` or `|x_k - x| <= C |x|`",
        ),
        (
            with("table = \"t.json\"\n", "rule = \"|x_k - x| <= 0.1\"\nfallback = 0.01\n"),
            "strategy[0].rule",
            "\"|x_k - x| <= 0.1\"",
            "the table file states the rule",
        ),
        (
            "[[strategy]]\nkind = \"periodic\"\nperiod = 0.1\ntable = \"t.json\"\n".to_string(),
            "strategy[0].table",
            "\"t.json\"",
            "does not apply to kind `periodic`",
        ),
        (
            "[[strategy]]\nkind = \"robust\"\nnu = [1, 1, 1, 1]\nfallback = 0.01\n".to_string(),
            "strategy[0].fallback",
            "0.01",
            "does not apply to kind `robust`",
        ),
    ];
    for (strategy, key, marker, msg) in cases {
        let text = linear(&strategy);
        let e = refused(&text);
        let at = text.rfind("[[strategy]]").unwrap();
        // The strategy starts a line: the marker's position in it, shifted by the lines before.
        let (l, c) = position(&text[at..], marker);
        let want = (text[..at].matches('\n').count() + l, c);
        assert_eq!((e.key.as_str(), e.position), (key, Some(want)), "{e}\n{strategy}");
        assert!(e.message.contains(msg), "{e}\n  wanted: {msg}");
    }
    // A box with an unknown key or a missing tau_lo: refused by the file's structure, with
    // the position.
    for (regions, msg) in [
        ("regions = [{ lower = [0.0], upper = [1.0], tau_lo = 0.1, tau = 1 }]\n", "unknown field `tau`"),
        ("regions = [{ lower = [0.0], upper = [1.0] }]\n", "missing field `tau_lo`"),
    ] {
        let text = linear(&with(regions, "fallback = 0.01\n"));
        let e = refused(&text);
        assert!(e.position.is_some() && e.message.contains(msg), "{e}");
    }
    // A parameter named `r` is refused, as in `nu`.
    let text = linear(&with(ok_regions, "fallback = 0.01\n")).replace("[model.parameters.k]", "[model.parameters.r]\nnominal = 1.0\n[model.parameters.k]");
    let e = refused(&text);
    assert_eq!(e.key, "strategy[0].fallback");
    assert!(e.message.contains("a parameter is named `r`"), "{e}");
}

// ---------------------------------------------------------------- reports

/// The fallback count is in the table, JSON and CSV of a batch with a region-table strategy
/// (empty or `-` for the others), and absent from those of a batch without one.
#[test]
fn reports_show_the_fallback_count_only_with_a_region_table() {
    let opts = BatchOptions { threads: Some(1), ..BatchOptions::default() };
    let p = problem(&linear(&format!("[[strategy]]\nkind = \"periodic\"\nperiod = 0.01\n{BOXES}")));
    let results = run_all(&p, &opts, &|_| {}).unwrap();
    let sims: Vec<u64> =
        p.initial_conditions.iter().map(|x0| p.simulator().run(&p.strategies[1].strategy, x0, &mut SampleRecorder::default()).fallback_updates).collect();
    let total: u64 = sims.iter().sum();
    assert!(total > 0);
    let sums: Vec<_> = results.iter().map(summarize).collect();
    assert_eq!((sums[0].fallback_updates, sums[1].fallback_updates), (None, Some(total)));
    let text = table(&p.name, &sums);
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[1].ends_with("  ok  fallback"), "{text}");
    assert!(lines[3].ends_with(" -"), "{text}");
    assert!(lines[4].ends_with(&format!(" {total}")), "{text}");
    let json = json_document(&p.name, &results);
    assert_eq!(json["strategies"][1]["fallback_updates"], total);
    assert!(json["strategies"][0].get("fallback_updates").is_none());
    assert_eq!(json["strategies"][1]["runs"][3]["fallback_updates"], sims[3]);
    assert!(json["strategies"][0]["runs"][0].get("fallback_updates").is_none());
    let summary = summary_csv(&results);
    let rows: Vec<&str> = summary.lines().collect();
    assert!(rows[0].ends_with(",runs,fallback_updates") && rows[1].ends_with(',') && rows[2].ends_with(&format!(",{total}")), "{summary}");
    let runs = runs_csv(&results, &p.model.states);
    let rows: Vec<&str> = runs.lines().collect();
    assert!(rows[0].ends_with(",t_end,fallback_updates"), "{runs}");
    assert!(rows[1].ends_with(','), "{runs}");
    assert!(rows[6 + 3].ends_with(&format!(",{}", sims[3])), "{runs}");

    let q = problem(&linear("[[strategy]]\nkind = \"periodic\"\nperiod = 0.01\n"));
    let results = run_all(&q, &opts, &|_| {}).unwrap();
    let sums: Vec<_> = results.iter().map(summarize).collect();
    assert!(!table(&q.name, &sums).contains("fallback"));
    assert!(!serde_json::to_string(&json_document(&q.name, &results)).unwrap().contains("fallback"));
    assert!(!summary_csv(&results).contains("fallback") && !runs_csv(&results, &q.model.states).contains("fallback"));
}
