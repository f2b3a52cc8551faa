#!/bin/bash
# Benchmark (not a test): CPU seconds of each process of an isolated run, read from /proc while
# it runs (utime + stime of the last look before each exits), beside the run's wall time.
# Usage: bench/graph_cpu.sh [slung run arguments]   (from the repository root; `make build` first)
# Default: the isolated thesis_step without the LiDAR chain (issue 12's layout).
set -u
args=("$@")
[ ${#args[@]} -eq 0 ] && args=(thesis_step --isolated --set vlp16.enabled=false
  --set tracker.enabled=false --set ekf.enabled=false --no-animation)
out=$(mktemp -d)
log="$out/run.log"
./slung run "${args[@]}" --force --out "$out/run" >"$log" 2>&1 &
runner=$!
declare -A cpu
while kill -0 "$runner" 2>/dev/null; do
  for pid in $(pgrep -f "lib/slung_[a-z]+/[a-z0-9_]+( |$)"); do
    name=$(tr '\0' ' ' </proc/"$pid"/cmdline 2>/dev/null | grep -oE "lib/slung_[a-z]+/[a-z0-9_]+" | head -1)
    ticks=$(awk '{print $14 + $15}' /proc/"$pid"/stat 2>/dev/null) && cpu[${name##*/}]=$ticks
  done
  sleep 0.5
done
hz=$(getconf CLK_TCK)
for name in "${!cpu[@]}"; do
  awk -v n="$name" -v t="${cpu[$name]}" -v hz="$hz" 'BEGIN {printf "%-12s %6.1f s CPU\n", n, t / hz}'
done | sort
grep "sim .* wall" "$log"
rm -rf "$out"
