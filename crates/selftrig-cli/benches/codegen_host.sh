#!/usr/bin/env bash
# Nanoseconds a call of the generated C on this host: the rigid body's robust sampler
# (`st_next_interval`, Theorem 1) and its controller (`st_control`), 2e7 calls each, three
# rounds, compiled with gcc -std=c99 -O2. Run from the repository's root after
# `cargo build --release -p selftrig-cli`.
set -euo pipefail
bin="${SELFTRIG_BIN:-target/release/selftrig}"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
"$bin" codegen examples/rigid-body.toml --strategy "robust self-triggered" --lang c --out "$dir/st" >/dev/null
cat > "$dir/bench.c" <<'C'
#include <stdio.h>
#include <time.h>
#include "st.h"
static double seconds(struct timespec a, struct timespec b) { return (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec); }
int main(void) {
    double x[ST_NX], u[ST_NU], acc = 0.0;
    const long n = 20000000;
    struct timespec a, b;
    long i;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (i = 0; i < n; ++i) { x[0] = 1e-7 * (double)(i % 1000); x[1] = 0.5; x[2] = -0.25; acc += st_next_interval(x); }
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("st_next_interval %.1f ns a call, ", 1e9 * seconds(a, b) / (double)n);
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (i = 0; i < n; ++i) { x[0] = 1e-7 * (double)(i % 1000); x[1] = 0.5; x[2] = -0.25; st_control(x, u); acc += u[0]; }
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("st_control %.1f ns a call (checksum %g)\n", 1e9 * seconds(a, b) / (double)n, acc);
    return 0;
}
C
gcc -std=c99 -D_POSIX_C_SOURCE=199309L -O2 -I"$dir/st" -o "$dir/bench" "$dir/bench.c" "$dir/st/st.c" -lm
for _ in 1 2 3; do "$dir/bench"; done
