#!/bin/bash
# Throughput across hosts: total env-steps/s and the learner's iteration time with one
# and with two actor hosts (network namespaces, tests/multihost/netns_lab.sh; needs root).
# Each actor is pinned to its own core; the learner runs unpinned. Fast preset defaults.
#
#   tests/multihost/scaling_bench.sh NAVRL_BINARY [SECONDS_PER_CASE=60] [WARMUP_S=15]
set -euo pipefail
navrl=$(realpath "$1"); seconds=${2:-60}; warmup=${3:-15}
here=$(cd "$(dirname "$0")" && pwd)
lab="$here/netns_lab.sh"
tag="sc$$"; tag=${tag:0:8}
work=$(mktemp -d /tmp/navrl_scaling.XXXXXX)
bash "$lab" check
cleanup() { bash "$lab" down "$tag" >/dev/null 2>&1 || true; }
trap cleanup EXIT
bash "$lab" up "$tag" learner=10.77.0.1 disc=10.77.0.2 a1=10.77.0.11 a2=10.77.0.12
ns() { echo "nv$tag-$1"; }
(cd "$work" && exec ip netns exec "$(ns disc)" fast-discovery-server -i 0 -l 10.77.0.2 -p 11811 -b \
   > "$work/discovery.log" 2>&1) &
sleep 1

run_case() {  # $1 = number of actor hosts
  local n=$1 dir="$work/hosts$1"
  mkdir -p "$dir"
  local common=(--dds-profile multihost --discovery 10.77.0.2:11811
                --set run.run_id=scaling-$$-$n --set run.run_dir=$dir/run
                --set train.max_minutes=$(python3 -c "print(($seconds + 20) / 60)"))
  ip netns exec "$(ns learner)" "$navrl" learner "${common[@]}" > "$dir/learner.log" 2>&1 &
  local learner=$!
  local actors=()
  for i in $(seq 1 "$n"); do
    ip netns exec "$(ns a$i)" "$navrl" actor --id "$i" --cpu $((i - 1)) "${common[@]}" \
      > "$dir/actor$i.log" 2>&1 &
    actors+=($!)
  done
  sleep "$seconds"
  kill -INT "$learner"; wait "$learner" || true
  for a in "${actors[@]}"; do wait "$a" || true; done
  python3 - "$dir/run/metrics.csv" "$warmup" "$n" <<'PY'
import csv, statistics, sys
rows = [r for r in csv.DictReader(open(sys.argv[1]))]
warm = float(sys.argv[2])
rows = [r for r in rows if float(r["wall_s"]) >= warm]
if len(rows) < 3:
    sys.exit(f"scaling: only {len(rows)} iterations after the warm-up in {sys.argv[1]}")
steps = float(rows[-1]["env_steps"]) - float(rows[0]["env_steps"])
wall = float(rows[-1]["wall_s"]) - float(rows[0]["wall_s"])
it = statistics.median(float(r["iteration_s"]) for r in rows[1:])
upd = statistics.median(float(r["update_s"]) for r in rows[1:])
print(f"{sys.argv[3]} {steps / wall:.0f} {it:.3f} {upd:.3f} {len(rows)}")
PY
}

echo "scaling: $seconds s per case, first $warmup s skipped; work dir $work" >&2
one=$(run_case 1); two=$(run_case 2)
printf "%-12s %14s %16s %14s %11s\n" "actor hosts" "env-steps/s" "iteration [s]" "update [s]" "iterations"
for r in "$one" "$two"; do
  read -r n sps it upd k <<< "$r"
  printf "%-12s %14s %16s %14s %11s\n" "$n" "$sps" "$it" "$upd" "$k"
done
read -r _ s1 _ <<< "$one"; read -r _ s2 _ <<< "$two"
python3 -c "print(f'scaling ratio (2 hosts / 1 host): {$s2 / $s1:.2f}')"
