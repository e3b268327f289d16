#!/usr/bin/env bash
# Cyclone DDS <-> navrl (Fast DDS 2.9): a short real `navrl train` (one actor, the default
# "local" UDPv4 profile) with a Cyclone DDS peer (cyclone_peer.c, types from idl/ by idlc)
# on its topics, in a DDS domain of its own.
#   - the peer decodes and checks heartbeats, episode ends and both kinds of weights
#     (SHA-256 recomputed) and exits 0 only if all of them arrived and were sane;
#   - the learner refuses the peer's chunk for another run (wrong_run) and its corrupted
#     chunk (malformed, checksum mismatch) with the reason in its log and the count in
#     metrics.csv, and accepts its well-formed chunk (actor 77 contributing, a PPO batch
#     that holds its 3-env chunk).
# usage: interop_test.sh PATH/TO/navrl PATH/TO/navrl_cyclone_peer DOMAIN_ID
set -u
navrl=$1
peer=$2
domain=$3
tmp=$(mktemp -d)
train_pid=
train_rc=
# SIGINT every 5 s (navrl train can miss one sent in its first second), up to 30 s for a
# clean exit (train_rc), else SIGKILL (137).
stop_train() {
  [ -n "$train_pid" ] || return
  for i in $(seq 0 299); do
    kill -0 "$train_pid" 2>/dev/null || break
    [ $((i % 50)) -eq 0 ] && kill -INT "$train_pid" 2>/dev/null
    sleep 0.1
  done
  kill -0 "$train_pid" 2>/dev/null && kill -KILL "$train_pid"
  wait "$train_pid"
  train_rc=$?
  train_pid=
}
cleanup() {
  stop_train
  rm -rf "$tmp"
}
trap cleanup EXIT
failures=0

check() {  # check NAME CONDITION_EXIT_CODE
  if [ "$2" -ne 0 ]; then
    echo "FAIL $1"
    failures=$((failures + 1))
  else
    echo "ok   $1"
  fi
}

# Cyclone refuses '-' in topic names (it reads the DDS spec's "-" as a typo for "_"), so
# the run id of a run that Cyclone peers join is [A-Za-z0-9_].
run_id=interop_$$
run=$tmp/run
horizon=8
num_envs=4
# Iterations of 256 steps (~1 s with one actor); a generous policy lag and VAE rounds every
# 4 iterations keep the peer's chunk, stamped with the versions of the newest weights it
# saw, within the gate's version window when the learner takes it. The VAE rounds also
# republish the encoder weights, which the peer needs to see.
cat >"$tmp/config.yaml" <<EOF
run: {run_id: $run_id, run_dir: $run, seed: 3}
ppo: {mode: async, horizon: $horizon, steps_per_iteration: 256, minibatch: 64, mini_epochs: 1,
      max_policy_lag: 10}
actor: {num_envs: $num_envs, depth_every: 8, heartbeat_ms: 200}
learner: {vae_every: 4, vae_batch: 4, vae_steps: 1, reservoir_frames: 64, actor_timeout_s: 5}
train: {max_minutes: 2, max_iterations: 0}
dds: {domain_id: $domain}
EOF

# Cyclone: unicast only, discovery by SPDP to the well-known ports of participant indices
# 0..20 on 127.0.0.1 (where navrl's Fast DDS participants listen), and the host's own
# interfaces: Fast DDS announces the host's non-loopback addresses, and Cyclone accepts a
# locator only on an interface it uses. All traffic stays on this host.
interfaces='<NetworkInterface name="lo"/>'
for name in $(ip -4 -o addr show up scope global 2>/dev/null | awk '{print $2}' | sort -u); do
  interfaces+="<NetworkInterface name=\"$name\"/>"
done
export CYCLONEDDS_URI="<CycloneDDS><Domain id=\"any\"><General><Interfaces>$interfaces</Interfaces>\
<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>\
<MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers>\
</Discovery></Domain></CycloneDDS>"

start=$(date +%s)
"$navrl" train --config "$tmp/config.yaml" --actors 1 >"$tmp/train.log" 2>&1 &
train_pid=$!

"$peer" --run-id "$run_id" --domain "$domain" --actors 1 --num-envs "$num_envs" \
  --horizon "$horizon" --timeout-s 60 >"$tmp/peer.log" 2>&1
peer_rc=$?
sed 's/^/    /' "$tmp/peer.log"
check "the Cyclone peer read heartbeats, episode ends and weights and wrote its chunks" $peer_rc

learner_log=$run/logs/learner.log
wrong_run="learner: dropped a chunk (wrong_run): chunk 0 of actor 90 is for run '$run_id-other', expected '$run_id'"
malformed="learner: dropped a chunk (malformed): chunk 0 of actor 91: checksum mismatch"
accepted="learner: actor 77 contributing (first chunk accepted"
# A metrics row (written per iteration) that counts both refusals, and a PPO batch that is
# not a multiple of the actor's 32-step chunks: it holds the peer's 24-step chunk.
metrics_show_peer() {
  python3 - "$run/metrics.csv" <<'EOF'
import csv, sys
try:
    rows = list(csv.DictReader(open(sys.argv[1])))
except OSError:
    sys.exit(1)
refused = any(float(r["dropped_malformed"]) >= 2 for r in rows)
batch = any(int(float(r["batch_steps"])) % 32 != 0 for r in rows)
sys.exit(0 if refused and batch else 1)
EOF
}
if [ $peer_rc -eq 0 ]; then
  # The chunks were acknowledged by the learner's reader; it takes them within an iteration
  # or two.
  for _ in $(seq 1 300); do
    if grep -qF "$accepted" "$learner_log" 2>/dev/null && metrics_show_peer; then break; fi
    sleep 0.1
  done
fi
grep -qF "$wrong_run" "$learner_log" 2>/dev/null
check "the learner refused the chunk for another run (wrong_run)" $?
grep -qF "$malformed" "$learner_log" 2>/dev/null
check "the learner refused the corrupted chunk (malformed, checksum mismatch)" $?
grep -qF "$accepted" "$learner_log" 2>/dev/null
check "the learner accepted the well-formed chunk (actor 77 contributing)" $?
! grep -qE "actor (90|91) contributing" "$learner_log" 2>/dev/null
check "the refused chunks' actors never contributed" $?
metrics_show_peer
check "metrics.csv: dropped_malformed >= 2 and a batch with the peer's 24-step chunk" $?

stop_train
# A train stopped by a signal ends with 0 (the learner stopped cleanly) or 130 (stopped
# before the learner was up).
[ $train_rc -eq 0 ] || [ $train_rc -eq 130 ]
check "navrl train stopped cleanly on SIGINT (exit $train_rc)" $?

echo "interop: $(($(date +%s) - start)) s"
if [ $failures -ne 0 ]; then
  echo "===== train.log (last 15 lines) ====="
  tail -15 "$tmp/train.log"
  echo "===== learner.log: chunks and actors ====="
  grep -E "dropped a|contributing|learner: actor" "$learner_log" 2>/dev/null | tail -20
  echo "interop: $failures check(s) failed"
  exit 1
fi
echo "interop: all checks passed"
