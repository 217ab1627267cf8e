//! Any text given as a scenario file: parse and validate it, describe it as `selftrig check`
//! does, and when it is valid simulate a short, capped version of every strategy from the
//! first initial condition and summarise the runs. Never a panic, a hang or an abort.
#![no_main]

use libfuzzer_sys::fuzz_target;
use selftrig::sim::Quiet;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else { return };
    let Ok(mut p) = selftrig::scenario::from_str(src, "fuzz.toml") else { return };
    let _ = selftrig::report::describe(&p, std::path::Path::new("fuzz.toml"));
    // Short runs: the fuzzer looks for crashes, not for long simulations.
    p.settings.horizon = p.settings.horizon.min(0.2);
    p.settings.max_updates = p.settings.max_updates.min(2_000);
    p.initial_conditions.truncate(1);
    let Some(x0) = p.initial_conditions.first().cloned() else { return };
    let sim = p.simulator();
    for s in &p.strategies {
        let r = sim.run(&s.strategy, &x0, &mut Quiet);
        let _ = r.status.word();
    }
});
