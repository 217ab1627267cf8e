//! Built-in scenarios, so that a new user starts from a working file.

/// `(name, description, TOML text)` of every built-in scenario.
pub const EXAMPLES: &[(&str, &str, &str)] = &[
    (
        "rigid-body",
        "the paper's rigid body, Table 1 setting (eta = 8 against a design for eta = 1, no disturbance)",
        include_str!("../../../examples/rigid-body.toml"),
    ),
    (
        "rigid-body-disturbed",
        "the paper's rigid body, Table 2 setting (w = 0.6 on x2dot for t in [7.4, 8.92) s)",
        include_str!("../../../examples/rigid-body-disturbed.toml"),
    ),
    (
        "rigid-body-robustness",
        "the paper's robustness claims, for `selftrig verify` (nominal prediction, event-triggered, robust)",
        include_str!("../../../examples/rigid-body-robustness.toml"),
    ),
    (
        "rigid-body-network",
        "the rigid body of Table 1 over a network (delays up to 0.2 ms, 10% packet loss, at most 2 in a row)",
        include_str!("../../../examples/rigid-body-network.toml"),
    ),
    (
        "batch-reactor-petc",
        "ETCetera's batch reactor under periodic event-triggered control (h = 10 ms, heartbeat 20, its quadratic rule), for `selftrig traffic`",
        include_str!("../../../examples/batch-reactor-petc.toml"),
    ),
    (
        "girard",
        "Girard's static and dynamic event triggering side by side (and Tabuada's relative rule) on Tabuada's linear loop, 30 states on |x| = 10",
        include_str!("../../../examples/girard.toml"),
    ),
];

/// The text of a built-in scenario.
pub fn example(name: &str) -> Option<&'static str> {
    EXAMPLES.iter().find(|(n, _, _)| *n == name).map(|(_, _, t)| *t)
}
