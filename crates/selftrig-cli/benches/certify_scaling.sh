#!/usr/bin/env bash
# How `selftrig certify` scales with the state dimension, and its timing bounds on ETCetera's
# nonlinear example against ETCetera's and against the sampled shortest intervals. Run from the
# repository's root:
#
#   crates/selftrig-cli/benches/certify_scaling.sh [PATH/TO/selftrig]
#
# Without a path (or SELFTRIG_BIN) it builds the release binary and the example
# `etcetera_min_intervals` (cargo, --jobs 1, into CARGO_TARGET_DIR or target/). Settings, from
# the environment: MAX_BOXES (the box budget of each case, default 1500000), CASE_TIMEOUT
# (seconds a case may take, default 300), THREADS (certify's worker threads, default 1),
# CHAIN_N and RING_N (the dimensions, default "2 3 ... 12" and "2 4 6 8 10"). The scenarios
# are written to a temporary directory. Prints Markdown tables; about 18 minutes on two shared cores.
#
# The families. Both prove the claim `|x_k - x| <= 0.1` (chain) or `<= 0.2` (ring) over every
# hold from `|x_k| <= 1`, every parameter in its range. The hold is a `homogeneous` sampler with
# `alpha = 0`, that is a constant `tau_star (1 + |x_k|^2)^0 = tau_star`, whose `rule =
# "lebesgue"` with `delta` is the rule it stands for: `verify` checks it and `certify` proves
# it as the deviation claim `|x_k - x| <= delta` (verify::check_of, certify's Claim::of). A
# `robust` or `lebesgue-stc` sampler would carry the claim `delta / L` only with the hold its
# formula gives; `homogeneous` gives exactly the period and the limit asked.
#
# - chain, n states: x_i' = u_i + 0.2 eta sin(x_{i+1}) (x_{n+1} = x_1), u_i = -x_i,
#   eta in [0.5, 1.5] (nominal 1); a hold of 50 ms, the limit 0.1.
# - ring, n = 2m states: m damped oscillators on a ring, p_j' = v_j,
#   v_j' = u_j + k (p_{j+1} - 2 p_j + p_{j-1}) (indices mod m), u_j = -p_j - 2 v_j,
#   k in [0.5, 1.5] (nominal 1); a hold of 20 ms, the limit 0.2. The largest deviation
#   `selftrig verify` finds (200 states on |x| = 1, the corners and 20 interior values of k)
#   is 0.14 (n = 4, k = 1.5): the claim holds with a margin of about 30%.
# - ETCetera's nonlinear example (examples/etcetera-nonlinear.toml): `certify --timing` on the
#   ball |x_k| <= 2.8285, which holds ETCetera's box [-2, 2]^2, 12 bisections of each
#   orthant, the search capped at ETCetera's heartbeat 0.021 s; per cell of ETCetera's 3 x 4
#   grid the least tau_lo of the table's boxes that meet the cell (a bound for every x_k of
#   the cell) and of those inside it (not a bound of the whole cell: the points near its faces
#   lie only in boxes that straddle them), against ETCetera's bound and the sampled minimum of
#   crates/selftrig/examples/etcetera_min_intervals.rs.
set -euo pipefail
target="${CARGO_TARGET_DIR:-target}"
bin="${1:-${SELFTRIG_BIN:-}}"
mins="${MIN_INTERVALS_BIN:-}"
if [ -z "$bin" ]; then
    cargo build --release -p selftrig-cli --jobs 1 >&2
    bin="$target/release/selftrig"
fi
if [ -z "$mins" ]; then
    cargo build --release -p selftrig --example etcetera_min_intervals --jobs 1 >&2
    mins="$target/release/examples/etcetera_min_intervals"
fi
max_boxes="${MAX_BOXES:-1500000}"
case_timeout="${CASE_TIMEOUT:-300}"
threads="${THREADS:-1}"
chain_n="${CHAIN_N:-2 3 4 5 6 7 8 9 10 11 12}"
ring_n="${RING_N:-2 4 6 8 10}"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT

cat > "$dir/gen.py" <<'PY'
import sys

def q(names):
    return "[" + ", ".join(f'"{s}"' for s in names) + "]"

def scenario(name, states, inputs, dynamics, law, param, tau, delta):
    return f'''name = "{name}"
[model]
states = {q(states)}
inputs = {q(inputs)}
dynamics = {q(dynamics)}
[model.parameters.{param}]
nominal = 1.0
range = [0.5, 1.5]
[controller]
law = {q(law)}
[simulation]
horizon = 1.0
[initial_conditions]
sphere = {{ radius = 1.0, count = 200 }}
[[strategy]]
name = "hold"
kind = "homogeneous"
tau_star = {tau}
alpha = 0.0
rule = "lebesgue"
delta = {delta}
'''

def chain(n):
    x = [f"x{i}" for i in range(1, n + 1)]
    u = [f"u{i}" for i in range(1, n + 1)]
    f = [f"u{i} + 0.2*eta*sin(x{i % n + 1})" for i in range(1, n + 1)]
    return scenario(f"chain-{n}", x, u, f, [f"-{s}" for s in x], "eta", 0.05, 0.1)

def ring(n):
    m = n // 2
    x, f = [], []
    for j in range(1, m + 1):
        nxt, prv = j % m + 1, (j - 2) % m + 1
        x += [f"p{j}", f"v{j}"]
        f += [f"v{j}", f"u{j} + k*(p{nxt} - 2*p{j} + p{prv})"]
    u = [f"u{j}" for j in range(1, m + 1)]
    return scenario(f"ring-{n}", x, u, f, [f"-p{j} - 2*v{j}" for j in range(1, m + 1)], "k", 0.02, 0.2)

print({"chain": chain, "ring": ring}[sys.argv[1]](int(sys.argv[2])), end="")
PY

cat > "$dir/row.py" <<'PY'
# One row of the table from certify's JSON (argv: family, n, exit status, JSON file, timeout).
import json, sys
family, n, rc, path, timeout = sys.argv[1:6]
if rc == "124":
    print(f"| {family} | {n} | timeout | - | > {timeout} | - |")
    sys.exit()
try:
    s = json.load(open(path))["strategies"][0]
except (OSError, ValueError, KeyError, IndexError):
    print(f"| {family} | {n} | error (exit {rc}) | - | - | - |")
    sys.exit()
verdict = s["verdict"]
if verdict == "undecided":
    verdict += f" (proved fraction {s['proved_fraction']:.4f})"
ratio = "-" if s["worst_ratio"] is None else f"{s['worst_ratio']:.5f}"
print(f"| {family} | {n} | {verdict} | {s['boxes']:,} | {s['seconds']:.2f} | {ratio} |")
PY

cat > "$dir/cells.py" <<'PY'
# Per cell of ETCetera's grid: our tau_lo, ETCetera's bound, the sampled minimum (argv: the
# certify --timing JSON, the CSV of etcetera_min_intervals).
import csv, json, sys
regions = json.load(open(sys.argv[1]))["timing"]["regions"]
print("| cell | x1 | x2 | sampled min [ms] | ETCetera [ms] | ours, boxes meeting the cell [ms] | ratio to ETCetera | ours, boxes inside [ms] | ratio to ETCetera |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for r in csv.DictReader(open(sys.argv[2])):
    a, b, c, d = (float(r[k]) for k in ("x1_lo", "x1_hi", "x2_lo", "x2_hi"))
    meet = min(g["tau_lo"] for g in regions if g["lower"][0] < b and g["upper"][0] > a and g["lower"][1] < d and g["upper"][1] > c)
    inside = min(g["tau_lo"] for g in regions if g["lower"][0] >= a and g["upper"][0] <= b and g["lower"][1] >= c and g["upper"][1] <= d)
    e, s = float(r["etcetera_lo"]), float(r["sampled_min"])
    print(f"| {r['cell']} | [{a:.3g}, {b:.3g}] | [{c:g}, {d:g}] | {1e3 * s:.4f} | {1e3 * e:.4f} | {1e3 * meet:.4f} | {meet / e:.3f} | {1e3 * inside:.4f} | {inside / e:.3f} |")
PY

echo "certify, |x_k| <= 1, --max-boxes $max_boxes, --threads $threads, timeout $case_timeout s a case ($("$bin" --version))"
echo
echo "| family | n | verdict | boxes | seconds | worst ratio |"
echo "| --- | --- | --- | --- | --- | --- |"
for family in chain ring; do
    if [ "$family" = chain ]; then dims="$chain_n"; else dims="$ring_n"; fi
    for n in $dims; do
        python3 "$dir/gen.py" "$family" "$n" > "$dir/$family-$n.toml"
        rc=0
        timeout "$case_timeout" "$bin" certify "$dir/$family-$n.toml" --radius 1 --max-boxes "$max_boxes" \
            --threads "$threads" --quiet --format json > "$dir/$family-$n.json" 2> "$dir/$family-$n.err" || rc=$?
        python3 "$dir/row.py" "$family" "$n" "$rc" "$dir/$family-$n.json" "$case_timeout"
        # 1 is "not every claim proved" (the row says which); anything else, its message.
        case "$rc" in 0 | 1 | 124) ;; *) cat "$dir/$family-$n.err" >&2 ;; esac
    done
done

echo
rc=0
timeout "$case_timeout" "$bin" certify --timing examples/etcetera-nonlinear.toml --strategy event --radius 2.8285 \
    --bisections 12 --cap 0.021 --threads "$threads" --quiet --format json > "$dir/timing.json" || rc=$?
if [ "$rc" != 0 ]; then
    echo "certify --timing on examples/etcetera-nonlinear.toml: exit $rc"
    exit 1
fi
python3 - "$dir/timing.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
print(f"certify --timing, ETCetera's nonlinear example, |x_k| <= 2.8285, 12 bisections, cap 0.021 s: "
      f"{len(d['timing']['regions']):,} boxes ({len(d['left_out'])} left out) in {d['seconds']:.2f} s")
PY
echo
"$mins" > "$dir/min.csv"
python3 "$dir/cells.py" "$dir/timing.json" "$dir/min.csv"

# ETCetera's own grid: the box [-2, 2]^2 in 3 x 4 cells, each certified whole.
echo
rc=0
timeout "$case_timeout" "$bin" certify --timing examples/etcetera-nonlinear.toml --strategy event --lower=-2,-2 --upper=2,2 \
    --grid 3,4 --cap 0.021 --threads "$threads" --quiet --format json > "$dir/grid.json" || rc=$?
if [ "$rc" != 0 ]; then
    echo "certify --timing --grid 3,4 on examples/etcetera-nonlinear.toml: exit $rc"
    exit 1
fi
python3 - "$dir/grid.json" "$dir/min.csv" <<'PY'
import csv, json, sys
d = json.load(open(sys.argv[1]))
cells = d["timing"]["regions"]
print(f"certify --timing, ETCetera's nonlinear example on its 3 x 4 grid of [-2, 2]^2, cap 0.021 s: "
      f"{len(cells)} cells ({len(d['left_out'])} left out) in {d['seconds']:.2f} s")
print()
print("| cell | x1 | x2 | sampled min [ms] | ETCetera [ms] | ours [ms] | ours / ETCetera | ours / sampled |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for r, c in zip(csv.DictReader(open(sys.argv[2])), cells):
    e, s, t = float(r["etcetera_lo"]), float(r["sampled_min"]), c["tau_lo"]
    a, b = c["lower"], c["upper"]
    print(f"| {r['cell']} | [{a[0]:.3g}, {b[0]:.3g}] | [{a[1]:g}, {b[1]:g}] | {1e3 * s:.4f} | {1e3 * e:.4f} | {1e3 * t:.4f} | {t / e:.4f} | {t / s:.4f} |")
PY
