#!/usr/bin/env bash
# Run one cargo-fuzz target for a while: fuzz/run.sh expr|scenario [SECONDS] [extra libFuzzer flags]
# Needs the nightly toolchain and `cargo install cargo-fuzz`. The corpus starts from the
# built-in scenarios (scenario) or fuzz/seeds/expr (expr) and grows in fuzz/corpus/TARGET;
# crashes and hangs land in fuzz/artifacts/TARGET.
set -euo pipefail
cd "$(dirname "$0")"
target="${1:?usage: fuzz/run.sh expr|scenario [SECONDS]}"
secs="${2:-600}"
shift $(( $# < 2 ? $# : 2 ))
mkdir -p "corpus/$target"
case "$target" in
  scenario)
    cp -n ../examples/*.toml ../crates/selftrig-cli/tests/golden/kinds.toml "corpus/$target/"
    dict=(-dict=scenario.dict) ;;
  expr)
    cp -n seeds/expr/* "corpus/$target/"
    dict=() ;;
  *) echo "unknown target $target" >&2; exit 2 ;;
esac
exec cargo +nightly fuzz run -O "$target" "corpus/$target" -- "${dict[@]}" \
  -max_total_time="$secs" -timeout=10 -rss_limit_mb=4096 -print_final_stats=1 "$@"
