//! A fault-injection campaign on `selftrig run --out` and `selftrig merge`: the sequences of
//! `tests/support/faults` for `--minutes M` from `--seed S`, then a summary (sequences,
//! faults injected by kind, outcomes by kind) and, for each kind of invariant violation, a
//! reproducer (the scenario and the operations).
//!
//! ```text
//! cargo build -p selftrig-cli
//! cargo run -p selftrig-cli --example fault_campaign -- --minutes 10 --seed 7
//! cargo run -p selftrig-cli --example fault_campaign -- --replay 0x1234abcd5678ef90
//! ```
//!
//! The binary is `--bin PATH`, or `selftrig` of the same target directory. `--keep` keeps the
//! directories of the sequences with a violation. Exit status 1 when any was found.

#[path = "../tests/support/faults/mod.rs"]
mod faults;

use faults::{Campaign, Limits};
use std::path::PathBuf;
use std::time::Duration;

struct Args {
    minutes: f64,
    seed: u64,
    bin: Option<PathBuf>,
    keep: bool,
    replay: Option<u64>,
}

fn number(s: &str) -> u64 {
    let parsed = match s.strip_prefix("0x") {
        Some(hex) => u64::from_str_radix(hex, 16),
        None => s.parse(),
    };
    parsed.unwrap_or_else(|_| usage(&format!("not a number: {s}")))
}

fn usage(why: &str) -> ! {
    eprintln!("{why}\nusage: fault_campaign [--minutes M] [--seed S] [--bin PATH] [--keep] [--replay SEQUENCE_SEED]");
    std::process::exit(2)
}

fn args() -> Args {
    let mut a = Args { minutes: 1.0, seed: 0, bin: None, keep: false, replay: None };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| usage(&format!("{flag} needs a value")));
        match flag.as_str() {
            "--minutes" => a.minutes = value().parse().unwrap_or_else(|_| usage("--minutes takes a number")),
            "--seed" => a.seed = number(&value()),
            "--bin" => a.bin = Some(value().into()),
            "--replay" => a.replay = Some(number(&value())),
            "--keep" => a.keep = true,
            _ => usage(&format!("unknown argument {flag}")),
        }
    }
    a
}

fn main() {
    let a = args();
    let bin = a
        .bin
        .clone()
        .or_else(faults::process::binary_beside_examples)
        .unwrap_or_else(|| usage("no selftrig binary beside this example: build it (cargo build -p selftrig-cli) or give --bin PATH"));
    let c = Campaign { bin, root: faults::scratch("selftrig-fault-campaign"), seed: a.seed, keep_failed: a.keep };
    let hooks = c.hooks();
    println!("binary {}; hooks: {hooks:?}", c.bin.display());
    let tally = match a.replay {
        Some(seed) => {
            let r = c.one(hooks, seed);
            println!("{}", r.reproducer());
            let mut t = faults::Tally::default();
            t.add(r);
            t
        }
        None => c.run(hooks, Limits { sequences: None, time: Some(Duration::from_secs_f64(a.minutes * 60.0)) }, |k, r| {
            println!("sequence {k} (seed {:#018x}): {} steps, {} violations", r.seed, r.steps.len(), r.violations());
        }),
    };
    println!("\n{}", tally.summary());
    print!("{}", tally.reproducers());
    if !a.keep {
        let _ = std::fs::remove_dir_all(&c.root);
    }
    std::process::exit(i32::from(!tally.failed.is_empty()));
}
