//! The generated C on an emulated Cortex-M4F: cross-compiled with
//! `arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -Os` (newlib's
//! libm) into a bare-metal program (`tests/support/cortex_m4/`) run under
//! `qemu-system-arm -M mps2-an386 -semihosting -icount shift=0`, which prints the outputs at
//! fixed states, compared with the same code compiled for the host (glibc), which the other
//! codegen tests compare with the library; and the code's `.text`/`.rodata` sizes and the
//! instructions a call takes (SysTick under `-icount`, calibrated on a loop of known length).
//!
//! The cases are the built-in examples' strategies with code, the certified table of the
//! paper's Table 1 (2,728 boxes, from `reproduce`), a region table and a table of
//! `nu2(r)` (polynomial laws and rules, so that only `sqrt`, `log1p`, `pow` and `expm1` come from the libraries): the inputs and rule
//! values are equal to the last bit (double precision is libgcc's soft float on the M4F, IEEE
//! like the host's; single is its FPU); the intervals within [`LOG1P_ULPS`] (newlib's `log1p`,
//! `pow` against glibc's). Skipped, saying so, without `arm-none-eabi-gcc` or
//! `qemu-system-arm` (`.ci/run` installs them).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::support::{self, codegen::*, tmpdir};
use selftrig::codegen::{Lang, Precision};
use selftrig::strategy::{SelfTrigger, Strategy};

/// The flags of the brief's target.
const FLAGS: [&str; 5] = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-Os"];

/// The fixed states per case.
const STATES: usize = 8;

/// Calls per timing loop.
const CALLS: usize = 200;

fn tools() -> bool {
    let ok = |c: &str| Command::new(c).arg("--version").output().is_ok_and(|o| o.status.success());
    ok("arm-none-eabi-gcc") && ok("qemu-system-arm")
}

fn support_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/support/cortex_m4")
}

/// A linear loop with a region table (16 boxes) and a table of `nu2(r)`: the `.rodata` of
/// tables.
const TABLES: &str = "name = \"tables\"\n[model]\nstates = [\"x1\", \"x2\"]\ninputs = [\"u\"]\ndynamics = [\"x2\", \"u\"]\n\
    [controller]\nlaw = [\"-x1 - 1.5*x2\"]\n[simulation]\nhorizon = 1.0\n[initial_conditions]\npoints = [[0.5, 0.0]]\n\
    [[strategy]]\nname = \"functional\"\nkind = \"robust\"\nnu = [\"0.3\", \"5.0\", { r = [0.0, 0.5, 0.5, 1.0, 2.5], value = [0.0, 1.5, 2.0, 2.5, 6.0] }, \"0.1\"]\n";

/// The region-table strategy of [`TABLES`]: a 4 x 4 grid of boxes on `[-1, 1]^2`.
fn region_table() -> String {
    let mut boxes = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            let (a, b) = (-1.0 + 0.5 * f64::from(i), -1.0 + 0.5 * f64::from(j));
            boxes.push(format!("{{ lower = [{a:?}, {b:?}], upper = [{:?}, {:?}], tau_lo = {:?} }}", a + 0.5, b + 0.5, 0.01 + 0.001 * f64::from(i + j)));
        }
    }
    format!("[[strategy]]\nname = \"table\"\nkind = \"region-table\"\nregions = [{}]\nfallback = \"0.01/(1 + r)\"\n", boxes.join(", "))
}

/// The built-in examples' strategies that have code, and those of [`TABLES`].
fn example_cases(dir: &Path) -> Vec<Case> {
    let mut cases = Vec::new();
    let tables = selftrig::scenario::from_str(&format!("{TABLES}{}", region_table()), "tables.toml").unwrap();
    for (i, s) in tables.strategies.iter().enumerate() {
        cases.push(Case { label: format!("tables, strategy `{}`", s.name), problem: tables.clone(), strategy: s.name.clone(), prefix: format!("t_{i}") });
    }
    // The certified table of the paper's Table 1 (2,728 boxes, `reproduce`'s table1.toml).
    let o = support::bin().arg("reproduce").arg("--out").arg(dir.join("reproduce")).output().unwrap();
    assert!(o.status.success(), "selftrig reproduce: {}", support::stderr(&o));
    let table1 = selftrig::scenario::load(&dir.join("reproduce/table1.toml")).unwrap();
    cases.push(Case { label: "Table 1's certified table".into(), problem: table1, strategy: "certified table".into(), prefix: "t1_table".into() });
    for name in ["rigid-body", "rigid-body-disturbed", "batch-reactor-petc", "girard"] {
        let file = support::example_file(dir, name);
        let p = selftrig::scenario::load(&file).unwrap();
        for (i, s) in p.strategies.iter().enumerate() {
            let refused = matches!(
                s.strategy,
                Strategy::Continuous | Strategy::ModelPrediction { .. } | Strategy::SelfTriggered(SelfTrigger::Isochronous(_) | SelfTrigger::IssGronwall(_))
            );
            if !refused {
                let prefix = format!("m{}_{i}", cases.len());
                cases.push(Case { label: format!("example {name}, strategy `{}`", s.name), problem: p.clone(), strategy: s.name.clone(), prefix });
            }
        }
    }
    cases
}

/// The firmware's `main`: for each case and its states the line the host harness prints,
/// then `T CASE TICKS` for `CALLS` calls of its interval or rule (and of the controller), and
/// a calibration line `C TICKS INSTRUCTIONS`.
fn firmware_main(cases: &[Case], inputs: &[Input], precision: Precision) -> String {
    let (t, bits, digits) = match precision {
        Precision::Double => ("double", "uint64_t", 16),
        Precision::Single => ("float", "uint32_t", 8),
    };
    let mut m = String::from("#include <stdint.h>\n#include <string.h>\n");
    for c in cases {
        let _ = writeln!(m, "#include \"{}.h\"", c.prefix);
    }
    let _ = write!(
        m,
        "void host_write(const char *s);\nvoid ticks_start(void);\nuint32_t ticks_elapsed(void);\n\
         static void put_bits({bits} u, int n) {{ char b[20]; int i; for (i = 0; i < n; ++i) {{ b[i] = \"0123456789abcdef\"[(u >> (4 * (n - 1 - i))) & 15]; }} b[n] = ' '; b[n + 1] = 0; host_write(b); }}\n\
         static void put({t} v) {{ {bits} u; memcpy(&u, &v, sizeof u); put_bits(u, {digits}); }}\n\
         static void put_u(uint32_t u) {{ put_bits(({bits})u, 8); }}\n\
         static volatile {t} sink;\n"
    );
    for (k, c) in cases.iter().enumerate() {
        let rows: Vec<&Input> = inputs.iter().filter(|i| i.case == k).collect();
        let arr = |f: &dyn Fn(&Input) -> &Vec<f64>| {
            rows.iter().map(|i| format!("{{{}}}", f(i).iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(", "))).collect::<Vec<_>>().join(", ")
        };
        let (n, pre) = (c.nx(), &c.prefix);
        let _ = writeln!(m, "static const {t} x{k}[{STATES}][{n}] = {{{}}};\nstatic const {t} xk{k}[{STATES}][{n}] = {{{}}};", arr(&|i| &i.x), arr(&|i| &i.xk));
        let call = match c.shape() {
            Shape::Sampler => format!("{pre}_next_interval(x{k}[j])"),
            Shape::Rule | Shape::Dynamic => format!("{pre}_rule_value(x{k}[j], xk{k}[j])"),
        };
        let line = match c.shape() {
            Shape::Sampler => format!("put({call});"),
            Shape::Rule => format!("put({call}); put_bits({pre}_event(x{k}[j], xk{k}[j]) ? 1 : 0, 1);"),
            Shape::Dynamic => format!(
                "{{ {pre}_dynamic s; int e; {pre}_dynamic_init(&s); put({call}); e = {pre}_event(x{k}[j], xk{k}[j], &s, ({t}){DT:?}); put(s.eta); put_bits(e ? 1 : 0, 1); }}"
            ),
        };
        let _ = write!(
            m,
            "static void case{k}(void) {{\n    int j; {t} u[8]; uint32_t a, b;\n    (void)xk{k};\n    for (j = 0; j < {STATES}; ++j) {{ {pre}_control(x{k}[j], u); for (a = 0; a < {m}; ++a) {{ put(u[a]); }} {line} host_write(\"\\n\"); }}\n\
             \x20   ticks_start(); for (j = 0; j < {CALLS}; ++j) {{ sink = {call_j}; }} a = ticks_elapsed();\n\
             \x20   ticks_start(); for (j = 0; j < {CALLS}; ++j) {{ {pre}_control(x{k}[j % {STATES}], u); sink = u[0]; }} b = ticks_elapsed();\n\
             \x20   host_write(\"T \"); put_u(a); put_u(b); host_write(\"\\n\");\n}}\n",
            m = c.nu(),
            call_j = call.replace("[j]", &format!("[j % {STATES}]")),
        );
    }
    m += "static uint32_t calibrate(void) {\n    uint32_t n = 100000;\n    ticks_start();\n    __asm__ volatile(\"1: subs %0, %0, #1\\n bne 1b\" : \"+r\"(n) : : \"cc\");\n    return ticks_elapsed();\n}\n";
    m += "int main(void) {\n";
    for k in 0..cases.len() {
        let _ = writeln!(m, "    case{k}();");
    }
    m += "    host_write(\"C \"); put_u(calibrate()); host_write(\"\\n\");\n    return 0;\n}\n";
    m
}

/// Builds and runs the firmware; the lines of outputs per input, the ticks per case, the
/// ticks of the calibration loop, and the sizes (`.text`, `.rodata`) of each case's object.
struct Run {
    lines: Vec<String>,
    ticks: Vec<(u32, u32)>,
    calibration: u32,
    sizes: Vec<(u64, u64)>,
}

fn gcc(dir: &Path, args: &[&str]) {
    let o = Command::new("arm-none-eabi-gcc").current_dir(dir).args(FLAGS).args(args).output().unwrap();
    assert!(o.status.success(), "arm-none-eabi-gcc {args:?}:\n{}", String::from_utf8_lossy(&o.stderr));
}

fn firmware(dir: &Path, cases: &[Case], inputs: &[Input], precision: Precision) -> Run {
    std::fs::create_dir_all(dir).unwrap();
    let strict = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c"];
    let mut objects = vec!["startup.o".to_string(), "main.o".to_string()];
    let mut sizes = Vec::new();
    for c in cases {
        for (name, text) in c.files(Lang::C, precision) {
            std::fs::write(dir.join(&name), text).unwrap();
        }
        let obj = format!("{}.o", c.prefix);
        gcc(dir, &[&strict[..], &[&format!("{}.c", c.prefix), "-o", &obj]].concat());
        sizes.push(section_sizes(&dir.join(&obj)));
        objects.push(obj);
    }
    std::fs::write(dir.join("main.c"), firmware_main(cases, inputs, precision)).unwrap();
    gcc(dir, &[&strict[..], &["main.c", "-o", "main.o"]].concat());
    let startup = support_dir().join("startup.c").display().to_string();
    gcc(dir, &["-std=c99", "-Wall", "-Wextra", "-Werror", "-c", &startup, "-o", "startup.o"]);
    let ld = support_dir().join("link.ld").display().to_string();
    let objs: Vec<&str> = objects.iter().map(String::as_str).collect();
    gcc(dir, &[&["-nostartfiles", "--specs=nosys.specs", "-T", &ld], &objs[..], &["-lm", "-o", "fw.elf"]].concat());
    let o = Command::new("qemu-system-arm")
        .current_dir(dir)
        .args([
            "-M",
            "mps2-an386",
            "-nographic",
            "-monitor",
            "none",
            "-serial",
            "none",
            "-semihosting-config",
            "enable=on,target=native",
            "-icount",
            "shift=0",
            "-kernel",
            "fw.elf",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "qemu: {}", String::from_utf8_lossy(&o.stderr));
    // QEMU writes the semihosting console to its standard error (with -nographic).
    let out = String::from_utf8(o.stderr).unwrap();
    let (mut lines, mut ticks, mut calibration) = (Vec::new(), Vec::new(), 0);
    for l in out.lines() {
        let hex = |w: &str| u32::from_str_radix(w, 16).unwrap();
        match l.split_whitespace().collect::<Vec<_>>().as_slice() {
            ["T", a, b] => ticks.push((hex(a), hex(b))),
            ["C", c] => calibration = hex(c),
            words if !words.is_empty() && words.iter().all(|w| w.chars().all(|c| c.is_ascii_hexdigit())) => lines.push(l.trim_end().to_string()),
            _ => {}
        }
    }
    Run { lines, ticks, calibration, sizes }
}

/// `.text` and `.rodata` (with `.data`, of which the generated code has none) of an object.
fn section_sizes(obj: &Path) -> (u64, u64) {
    let o = Command::new("arm-none-eabi-size").arg("-A").arg(obj).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let size = |prefix: &str| -> u64 { text.lines().filter(|l| l.starts_with(prefix)).filter_map(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok()).sum() };
    (size(".text"), size(".rodata") + size(".data"))
}

/// The hex words of a host harness line, for the comparison.
fn host_lines(exe: &Path, inputs: &[Input], precision: Precision) -> Vec<(Vec<f64>, Option<bool>)> {
    run(exe, inputs, precision)
}

fn parse(line: &str, precision: Precision) -> (Vec<f64>, Option<bool>) {
    let words: Vec<&str> = line.split_whitespace().collect();
    let (vals, flag) = match words.last() {
        Some(f) if f.len() == 1 => (&words[..words.len() - 1], Some(*f == "1")),
        _ => (&words[..], None),
    };
    let v = vals
        .iter()
        .map(|w| match precision {
            Precision::Double => f64::from_bits(u64::from_str_radix(w, 16).unwrap()),
            Precision::Single => f64::from(f32::from_bits(u32::from_str_radix(w, 16).unwrap())),
        })
        .collect();
    (v, flag)
}

#[test]
fn generated_c_on_an_emulated_cortex_m4f_matches_the_host() {
    if !tools() {
        // CI installs the tools and sets SELFTRIG_REQUIRE_M4, so that there a missing tool fails.
        assert!(std::env::var_os("SELFTRIG_REQUIRE_M4").is_none(), "SELFTRIG_REQUIRE_M4 is set but arm-none-eabi-gcc or qemu-system-arm is missing");
        eprintln!("skipped: arm-none-eabi-gcc or qemu-system-arm is not installed (.ci/run installs them)");
        return;
    }
    let dir = tmpdir("m4");
    let cases = example_cases(&dir);
    let ins: Vec<Input> = inputs(&cases, STATES, 12);
    for precision in [Precision::Double, Precision::Single] {
        let tag = if precision == Precision::Double { "double" } else { "single" };
        let m4 = firmware(&dir.join(format!("m4-{tag}")), &cases, &ins, precision);
        let host = host_lines(&build_c(&dir.join(format!("host-{tag}")), &cases, precision), &ins, precision);
        assert_eq!(m4.lines.len(), ins.len(), "{tag}: one line per state:\n{}", m4.lines.join("\n"));
        let mut worst = 0;
        for ((i, line), h) in ins.iter().zip(&m4.lines).zip(&host) {
            let c = &cases[i.case];
            let got = parse(line, precision);
            let interval = c.shape() == Shape::Sampler && interval_tol(c, false) != Tol::Bits;
            for (j, (&a, &b)) in got.0.iter().zip(&h.0).enumerate() {
                let u = if precision == Precision::Double { ulps(a, b) } else { ulps32(a as f32, b as f32) };
                let bound = if interval && j == c.nu() { LOG1P_ULPS } else { 0 };
                assert!(u <= bound, "{tag} {} at x = {:?}: value {j}: M4 {a:e}, host {b:e} ({u} ulps)", c.label, i.x);
                worst = worst.max(u);
            }
            assert_eq!(got.1, h.1, "{tag} {}: the event flag", c.label);
        }
        // The calibration loop is 2 instructions an iteration (subs, bne) for 100,000.
        let per_tick = 200_000.0 / f64::from(m4.calibration);
        for (k, c) in cases.iter().enumerate() {
            let (a, b) = m4.ticks[k];
            let (text, rodata) = m4.sizes[k];
            eprintln!(
                "M4F {tag} {}: .text {text} B, .rodata {rodata} B; {:.0} instructions a call of the {}, {:.0} of the controller (with the loop)",
                c.label,
                f64::from(a) * per_tick / CALLS as f64,
                if c.shape() == Shape::Sampler { "interval" } else { "rule" },
                f64::from(b) * per_tick / CALLS as f64
            );
        }
        eprintln!("M4F {tag}: {} states, intervals within {worst} ulps of the host", ins.len());
    }
}
