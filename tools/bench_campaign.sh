#!/usr/bin/env bash
# Campaign throughput on one and two threads (RAYON_NUM_THREADS), interleaved 1, 2, 1, 2 so
# that a shared machine's load falls on both alike, and the time of one closed loop.
#
#   tools/bench_campaign.sh            # 200 runs of 10 s, four controllers each
#   RUNS=50 DURATION=10 tools/bench_campaign.sh
#
# Needs `cargo build --release -p scara-tools`. Prints each run's figures, then the ratios.
set -euo pipefail
cd "$(dirname "$0")/.."
SCARA=${SCARA:-target/release/scara}
RUNS=${RUNS:-200}
DURATION=${DURATION:-10}
PARAMS=${PARAMS:-tests/data/fitted.toml}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$SCARA" tune --params "$PARAMS" --out "$work/tuned.toml" --target-bound 1.2 \
  --torque-limit 200,150 >/dev/null

# One closed loop alone in the same session: `scara simulate`, NRC with the tuned gains,
# the same 10 s sinusoid, 20 times (process start included), best of them.
single=$(python3 - "$SCARA" "$PARAMS" "$work/tuned.toml" "$DURATION" <<'PY'
import subprocess, sys, time
scara, params, gains, duration = sys.argv[1:5]
best = float("inf")
for _ in range(20):
    t = time.perf_counter()
    subprocess.run([scara, "simulate", "--params", params, "--gains", gains,
                    "--duration", duration], check=True, stdout=subprocess.DEVNULL)
    best = min(best, time.perf_counter() - t)
print(best)
PY
)

declare -A seconds
for round in 1 2; do
  for threads in 1 2; do
    line=$(RAYON_NUM_THREADS=$threads "$SCARA" campaign --params "$PARAMS" \
      --gains "$work/tuned.toml" --runs "$RUNS" --duration "$DURATION" --seed 1 \
      --out "$work/c$threads" | head -1)
    echo "threads $threads, round $round: $line"
    s=$(sed -E 's/.* in ([0-9.]+) s on .*/\1/' <<<"$line")
    seconds[$threads]="${seconds[$threads]:-} $s"
  done
done
cmp "$work/c1/runs.csv" "$work/c2/runs.csv" && echo "runs.csv identical on 1 and 2 threads"

python3 - "$RUNS" "$DURATION" "${seconds[1]}" "${seconds[2]}" "$single" <<'PY'
import sys
runs, duration = int(sys.argv[1]), float(sys.argv[2])
single = float(sys.argv[5])
one = min(map(float, sys.argv[3].split()))
two = min(map(float, sys.argv[4].split()))
loops = 4 * runs
print(f"best of 2: 1 thread {one:.2f} s, 2 threads {two:.2f} s: speed-up {one / two:.2f}x")
print(f"runs per second per core: 1 thread {runs / one:.2f}, 2 threads {runs / two / 2:.2f}")
print(f"one closed loop of {duration:g} s (with its metrics and certificate), 1 thread: "
      f"{1000 * one / loops:.1f} ms; `scara simulate` alone, best of 20: {1000 * single:.1f} ms")
print(f"extrapolated, not measured: 10,000 runs x {duration:g} s x 4 controllers on 2 threads: "
      f"{10000 / (runs / two) / 60:.1f} min")
PY
