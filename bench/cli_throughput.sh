#!/bin/sh
# bench/cli_throughput.sh -- build/axxb against the parse-only floor (build/parse_floor:
# the same reader and number parser, tools/stream.c, and nothing else) on a generated
# 200,000-sample stream, and axxb's peak memory for 1,000 against 10,000,000 samples.
# A benchmark, not a test: it prints numbers and the targets beside them; `make
# bench-cli` runs it (not `make test`). Targets: axxb's time within 1.5x of the floor's,
# and at least 300,000 samples/s.
#
#   BUILD=build N=200000 BIG=10000000 RUNS=3 MODES="fused paper" sh bench/cli_throughput.sh
#
# Two streams, since what axxb costs beyond parsing is the library's solves:
#   stations     axxb-sim's default, the seed's protocol: every sample a new station,
#                so about one sample in three completes a motion pair and is solved;
#   camera-rate  --substeps 30: each move between stations sampled 30 times, like a
#                camera-rate log (the ETH streams of ../shared/data/real look so).
set -eu
cd "$(dirname "$0")/.."

BUILD=${BUILD:-build}
N=${N:-200000}
BIG=${BIG:-10000000}
RUNS=${RUNS:-3}
# fused is the default mode; paper, the seed's, solves each calibration from two motions
MODES=${MODES:-fused paper}
T=$BUILD/bench
mkdir -p "$T"

if [ ! -x /usr/bin/time ]; then
    echo "installing time (for peak RSS)"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq time >/dev/null
fi

now_ns() { date +%s%N; }

# best_of CMD...: the least wall time of RUNS runs, in nanoseconds
best_of() {
    best=""
    i=0
    while [ $i -lt "$RUNS" ]; do
        t0=$(now_ns)
        "$@" >/dev/null
        t1=$(now_ns)
        dt=$((t1 - t0))
        if [ -z "$best" ] || [ $dt -lt "$best" ]; then best=$dt; fi
        i=$((i + 1))
    done
    echo "$best"
}

throughput() { # NAME SIM-ARGS...
    name=$1
    shift
    f=$T/$name.txt
    "$BUILD/axxb-sim" --stations "$N" --seed 1 "$@" >"$f"
    cat "$f" >/dev/null # into the page cache for both
    floor=$(best_of "$BUILD/parse_floor" "$f")
    awk -v name="$name" -v n="$N" -v f="$floor" -v bytes="$(wc -c <"$f")" 'BEGIN {
        printf "%-12s %d samples (%.1f MB)\n", name, n, bytes / 1e6
        printf "  parse floor   %8.3f s  %9.0f samples/s\n", f / 1e9, n / (f / 1e9)
    }'
    for mode in $MODES; do
        axxb=$(best_of "$BUILD/axxb" --mode "$mode" "$f")
        calibs=$("$BUILD/axxb" --mode "$mode" "$f" |
            sed -n 's/.*"event":"summary".*"calibrations":\([0-9]*\).*/\1/p')
        awk -v mode="$mode" -v n="$N" -v f="$floor" -v a="$axxb" -v c="$calibs" 'BEGIN {
            ar = n / (a / 1e9); ratio = a / f
            printf "  axxb %-8s %8.3f s  %9.0f samples/s   (target >= 300000: %s)\n", mode, a / 1e9,
                   ar, (ar >= 300000 ? "met" : "NOT met")
            printf "    / floor     %8.2fx                        (target <= 1.5x: %s)", ratio,
                   (ratio <= 1.5 ? "met" : "NOT met")
            printf "   %d calibrations (1 in %.0f samples)\n", c, (c > 0 ? n / c : 0)
        }'
    done
}

echo "axxb CLI throughput: best of $RUNS runs, output to /dev/null (events flushed one by one)"
throughput stations
throughput camera-rate --substeps 30

# Peak RSS of axxb alone (the generator writes into the pipe), small stream and huge.
rss() { # SAMPLES
    "$BUILD/axxb-sim" --stations "$1" --substeps 30 --seed 2 |
        /usr/bin/time -f "%M" -o "$T/rss" "$BUILD/axxb" >/dev/null || true
    cat "$T/rss"
}
echo "peak RSS of axxb (camera-rate stream piped from axxb-sim):"
small=$(rss 1000)
echo "  1000 samples:       $small KiB"
big=$(rss "$BIG")
echo "  $BIG samples:   $big KiB"
awk -v s="$small" -v b="$big" 'BEGIN {
    printf "  ratio %.3f (target within 10%%: %s)\n", b / s, (b <= 1.1 * s) ? "met" : "NOT met" }'
