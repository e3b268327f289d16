#!/usr/bin/env bash
# The navrl binary as users run it: every subcommand's --help, exit codes of bad input,
# the effective config, a short two-process `bench dds` and a tiny `bench e2e` with their
# JSON keys.
# usage: cli_smoke_test.sh PATH/TO/navrl SOURCE_DIR
set -u
navrl=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
passes=0

check() {  # check NAME EXPECTED_EXIT COMMAND... ; output in $tmp/out
  local name=$1 want=$2
  shift 2
  "$@" >"$tmp/out" 2>&1
  local got=$?
  if [ "$got" -ne "$want" ]; then
    echo "FAIL $name: exit $got, expected $want"
    sed 's/^/    /' "$tmp/out" | tail -20
    failures=$((failures + 1))
  else
    passes=$((passes + 1))
  fi
}

json_holds() {  # json_holds FILE PYTHON_EXPR ; the expression sees the parsed file as r
  python3 -c "import json, sys; r = json.load(open(sys.argv[1])); sys.exit(0 if ($2) else 1)" "$1"
}

expect_output() {  # expect_output NAME TEXT
  if ! grep -qF -- "$2" "$tmp/out"; then
    echo "FAIL $1: output lacks '$2'"
    sed 's/^/    /' "$tmp/out" | tail -20
    failures=$((failures + 1))
  else
    passes=$((passes + 1))
  fi
}

check "navrl --help" 0 "$navrl" --help
expect_output "help lists config" "config"
expect_output "help lists bench" "bench"
check "navrl --version" 0 "$navrl" --version

# Every subcommand (and nested subcommand) listed in help answers --help with exit 0.
for sub in $("$navrl" --help | awk '/^Subcommands:/{on=1;next} on&&NF{print $1}'); do
  check "navrl $sub --help" 0 "$navrl" "$sub" --help
  for nested in $("$navrl" "$sub" --help | awk '/^Subcommands:/{on=1;next} on&&NF{print $1}'); do
    check "navrl $sub $nested --help" 0 "$navrl" "$sub" "$nested" --help
  done
done

for sub in actor learner train; do
  check "help lists $sub" 0 "$navrl" --help
  expect_output "help lists $sub" "$sub"
done

# Training commands: bad flags and values exit 2, runtime problems 1, with a clear message.
check "train bad budget" 2 "$navrl" train --max-minutes -1
check "train bad mode" 2 "$navrl" train --set ppo.mode=fast
expect_output "ppo.mode choices named" "ppo.mode"
check "train bad cpus" 2 "$navrl" train --set train.cpus=0,x
expect_output "train.cpus message" "expected core numbers"
check "actor missing core" 1 "$navrl" actor --cpu 4000
expect_output "actor core message" "does not exist"
check "learner missing VAE" 1 "$navrl" learner --set learner.vae="$tmp/none.blob" \
  --set run.run_dir="$tmp/lrun" --set run.run_id="smokevae$$"
expect_output "learner VAE message" "cannot load VAE"
check "learner resume without checkpoint" 1 "$navrl" learner --resume \
  --set run.run_dir="$tmp/empty_run" --set run.run_id="smokeres$$"
expect_output "learner resume message" "no checkpoint"
printf 'garbage' >"$tmp/bad.blob"
check "learner corrupt VAE" 1 "$navrl" learner --set learner.vae="$tmp/bad.blob" \
  --set run.run_dir="$tmp/lrun2" --set run.run_id="smokebad$$"
expect_output "learner corrupt VAE message" "neither a model blob nor a checkpoint"
check "learner init_from garbage" 1 "$navrl" learner --set learner.init_from="$tmp/bad.blob" \
  --set run.run_dir="$tmp/lrun3" --set run.run_id="smokeinit$$"
expect_output "learner init_from garbage named" "bad.blob"
check "train resume with init-from" 1 "$navrl" train --resume \
  --init-from "$src/deploy/models/policy_128x72.ckpt" --run-dir "$tmp/trun"
expect_output "resume and init-from message" "exclude each other"
# The committed reference policy: a slim copy from it still flies in navrl eval.
check "policy-file of the reference" 0 "$navrl" policy-file \
  "$src/deploy/models/policy_128x72.ckpt" -o "$tmp/policy.ckpt"
check "policy-file of garbage" 1 "$navrl" policy-file "$tmp/bad.blob" -o "$tmp/p2.ckpt"
expect_output "policy-file garbage named" "bad.blob"
check "eval the reference policy" 0 "$navrl" eval --checkpoint "$tmp/policy.ckpt" --episodes 2 \
  --layouts level5 --workers 1 --no-baseline -o "$tmp/evref" --json "$tmp/evref.json"
check "reference eval json" 0 json_holds "$tmp/evref.json" "r['level5']['episodes'] == 2"
check "eval json says what the collisions hit" 0 json_holds "$tmp/evref.json" \
  "sum(r['level5']['collisions_by_surface'].values()) == r['level5']['collisions'] >= r['level5']['collisions_out_of_view']"
check "eval collisions table" 0 grep -q "outside the camera's view" "$tmp/evref/nominal/collisions.md"
# --compare: the slim copy and the checkpoint it came from fly the same episodes alike, so
# every difference is 0, for each of the four rates, in every study asked for.
check "eval compare" 0 "$navrl" eval --compare "$tmp/policy.ckpt" \
  "$src/deploy/models/policy_128x72.ckpt" --episodes 4 --layouts level5 --studies nominal \
  mirrored --workers 1 -o "$tmp/evcmp"
check "compare rows and zero differences" 0 python3 -c "
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert [r['study'] for r in rows] == ['nominal'] * 4 + ['mirrored'] * 4, rows
assert [r['rate'] for r in rows] == ['timeout', 'goal reached', 'collision', 'out of bounds'] * 2, rows
assert all(float(r['diff']) == 0 and r['a'] == r['b'] for r in rows), rows
" "$tmp/evcmp/compare.csv"
# --obstacle-cap reaches the workers: with the open space above the obstacles filled, the
# reference climbs out of level-7 worlds far more often (59 % against 1 % over 500 episodes).
for cap in 0 1; do
  check "eval obstacle cap $cap" 0 "$navrl" eval --checkpoint "$tmp/policy.ckpt" --episodes 24 \
    --layouts level7 --workers 2 --no-baseline --obstacle-cap $cap -o "$tmp/evcap$cap" \
    --json "$tmp/evcap$cap.json"
done
check "capped worlds leave the bounds more" 0 python3 -c "
import json, sys
o, c = (json.load(open(f))['level7'] for f in sys.argv[1:])
assert c['out_of_bounds'] >= o['out_of_bounds'] + 5, (o['out_of_bounds'], c['out_of_bounds'])
" "$tmp/evcap0.json" "$tmp/evcap1.json"
# Without --obstacle-cap the command line's sim.obstacle_cap_m sets the cap: the same episodes.
check "eval obstacle cap from --set" 0 "$navrl" eval --checkpoint "$tmp/policy.ckpt" \
  --episodes 24 --layouts level7 --workers 2 --no-baseline --set sim.obstacle_cap_m=1 \
  -o "$tmp/evcapset" --json "$tmp/evcapset.json"
check "--set sim.obstacle_cap_m flies the --obstacle-cap worlds" 0 python3 -c "
import json, sys
f, s = (json.load(open(p))['level7'] for p in sys.argv[1:])
keys = [k for k in f if k.endswith('_rate') or k in ('out_of_bounds', 'collisions', 'episodes')]
assert keys and all(f[k] == s[k] for k in keys), [(k, f[k], s[k]) for k in keys]
" "$tmp/evcap1.json" "$tmp/evcapset.json"
check "eval obstacle cap out of range" 2 "$navrl" eval --straight --obstacle-cap 11
expect_output "obstacle cap range message" "obstacle-cap"
check "eval the sensor-noise study" 0 "$navrl" eval --checkpoint "$tmp/policy.ckpt" --episodes 2 \
  --layouts level5 --studies sensor_noise --workers 1 --no-baseline -o "$tmp/evsensor"
check "sensor-noise table" 0 test -s "$tmp/evsensor/sensor_noise/table.md"
# The encoder's arithmetic: fp32 everywhere; bf16 only where the CPU has AVX512-BF16.
check "eval with the fp32 encoder" 0 "$navrl" eval --checkpoint "$tmp/policy.ckpt" --episodes 2 \
  --layouts level5 --workers 1 --no-baseline -o "$tmp/evfp32" --set actor.encoder_precision=fp32
if grep -qw avx512_bf16 /proc/cpuinfo; then
  check "eval with the bf16 encoder" 0 "$navrl" eval --checkpoint "$tmp/policy.ckpt" \
    --episodes 2 --layouts level5 --workers 1 --no-baseline -o "$tmp/evbf16" \
    --set actor.encoder_precision=bf16
else
  check "eval with bf16 on a CPU without it" 1 "$navrl" eval --checkpoint "$tmp/policy.ckpt" \
    --episodes 2 --layouts level5 --workers 1 --no-baseline -o "$tmp/evbf16" \
    --set actor.encoder_precision=bf16
  expect_output "bf16 refusal names the instructions" "AVX512-BF16"
fi
check "eval with an unknown encoder precision" 2 "$navrl" eval --checkpoint "$tmp/policy.ckpt" \
  --set actor.encoder_precision=fp16
expect_output "encoder precision choices" "auto, fp32, bf16"

# Evaluation: the scripted policy needs no checkpoint; bad input is named.
check "eval without checkpoint" 1 "$navrl" eval
expect_output "eval checkpoint message" "give --checkpoint"
check "eval missing checkpoint" 1 "$navrl" eval --checkpoint "$tmp/none.ckpt"
expect_output "eval missing checkpoint message" "none.ckpt"
check "eval unknown study" 1 "$navrl" eval --straight --studies bogus --episodes 1 -o "$tmp/ev0"
expect_output "eval study message" "unknown study 'bogus'"
check "eval straight" 0 "$navrl" eval --straight --episodes 2 --layouts easy,level1 --workers 2 \
  -o "$tmp/ev" --json "$tmp/ev.json"
for f in report.md nominal/table.md nominal/table.csv nominal/easy_topdown.png; do
  if [ -s "$tmp/ev/$f" ]; then passes=$((passes + 1)); else
    echo "FAIL eval output $f missing"; failures=$((failures + 1)); fi
done
check "eval json has layouts" 0 json_holds "$tmp/ev.json" "r['level1']['episodes'] == 2 and r['easy']['episodes'] == 2"
# Beside every result: the straight baseline and the shortest path (fixed layouts only).
check "eval json has the baseline" 0 json_holds "$tmp/ev.json" "r['easy']['straight_goal_reached_rate'] >= 0"
check "eval json has the shortest path" 0 json_holds "$tmp/ev.json" "10 <= r['easy']['shortest_path_m'] < 20"
check "eval table has the columns" 0 grep -q "straight baseline goal reached" "$tmp/ev/nominal/table.md"
# The model-based baseline flies like a policy and reports its compute time.
check "eval ceres planner" 0 "$navrl" eval --planner ceres --episodes 2 --layouts level1 \
  --no-baseline -o "$tmp/evp" --json "$tmp/evp.json"
check "planner json" 0 json_holds "$tmp/evp.json" "r['level1']['episodes'] == 2 and r['level1']['act_ms_per_step'] > 0"
check "eval straight and planner" 1 "$navrl" eval --straight --planner ceres --episodes 1
expect_output "eval planner conflict message" "exclude each other"
check "eval unknown baseline" 1 "$navrl" eval --straight --baselines bogus --episodes 1 -o "$tmp/ev0"
expect_output "eval baseline message" "unknown baseline 'bogus'"
# System identification: a simulator flight, then the errors a user meets.
check "sysid excitation" 0 "$navrl" sysid --excite first_order --duration 30 -o "$tmp/fo.yaml"
expect_output "sysid table" "time const [s]"
check "sysid params readable" 0 "$navrl" config --set sim.dynamics=first_order \
  --set sim.first_order_params="$tmp/fo.yaml"
check "sysid without input" 1 "$navrl" sysid -o "$tmp/x.yaml"
expect_output "sysid input message" "give an INPUT"
printf 'time_s,u_cmd\n0,1\n' > "$tmp/bad.csv"
check "sysid bad csv" 1 "$navrl" sysid "$tmp/bad.csv" -o "$tmp/x.yaml"
expect_output "sysid csv message" "no column 'w_cmd'"
check "sysid not a log" 1 "$navrl" sysid "$tmp/bad.blob" -o "$tmp/x.yaml"
check "first_order missing params" 2 "$navrl" config --set sim.first_order_params="$tmp/none.yaml"
expect_output "first_order params message" "sim.first_order_params"
# --set reaches the worker processes: at 0.1 m/s the 10 m of level 1 take 100 s, beyond its
# 20 s episodes, so nothing reaches the goal that the defaults reach every time.
check "eval set reaches workers" 0 "$navrl" eval --straight --episodes 2 --layouts level1 \
  --workers 2 --no-baseline -o "$tmp/ev_slow" --json "$tmp/ev_slow.json" --set sim.u_max_mps=0.1
check "eval slow never reaches" 0 json_holds "$tmp/ev_slow.json" "r['level1']['goal_reached_rate'] == 0"
check "eval level1 reached" 0 json_holds "$tmp/ev.json" "r['level1']['goal_reached_rate'] == 1"
# --obstacle-height picks the variant: the door layout's fences can be overflown at asset
# height (14.0 m) but not at ceiling height (16.0 m, through the door).
check "eval asset variant" 0 "$navrl" eval --straight --episodes 1 --layouts wall-door \
  --no-baseline --obstacle-height asset -o "$tmp/ev_asset" --json "$tmp/ev_asset.json"
check "asset shortest path" 0 json_holds "$tmp/ev_asset.json" "14.0 <= r['wall-door']['shortest_path_m'] < 14.1"
# Any layout path works, absolute or relative: output files are named by the file's stem.
mkdir -p "$tmp/lay"
cp "$src/deploy/envs/easy.yaml" "$tmp/lay/mine.yaml"
check "eval absolute layout path" 0 "$navrl" eval --straight --episodes 1 --layouts "$tmp/lay/mine.yaml" \
  --no-baseline --workers 1 -o "$tmp/ev_abs"
check "eval absolute layout output" 0 test -s "$tmp/ev_abs/nominal/mine_topdown.png"
check "eval relative layout path" 0 bash -c "cd '$tmp' && '$navrl' eval --straight --episodes 1 \
  --layouts lay/mine.yaml --no-baseline --workers 1 -o ev_rel"
check "eval relative layout output" 0 test -s "$tmp/ev_rel/nominal/mine_topdown.png"

# check-layout: the door layout and generated level-3 worlds are solvable (exit 0, JSON keyed
# by layout); a fence wall without a door is not (exit 1, named).
check "check-layout" 0 "$navrl" check-layout --layouts wall-door,level3 --worlds 2 \
  --json "$tmp/cl.json"
check "check-layout json" 0 json_holds "$tmp/cl.json" \
  "r['wall-door']['solvable'] is True and r['level3']['solvable'] is True and r['wall-door']['straight_line_blocked'] is True and r['wall-door']['shortest_path_m'] > 14"
cat > "$tmp/shut.yaml" <<'YAML'
size: [20, 10]
max_steps: 160
spawn: {position: [-7, 0, 1.5]}
goal: [7, 0, 1.5]
obstacles:
  - {type: fence, position: [0, -4]}
  - {type: fence, position: [0, -2]}
  - {type: fence, position: [0, 0]}
  - {type: fence, position: [0, 2]}
  - {type: fence, position: [0, 4]}
YAML
check "check-layout unsolvable" 1 "$navrl" check-layout --layouts "$tmp/shut.yaml"
expect_output "unsolvable named" "no collision-free path"
check "bad obstacle height" 2 "$navrl" check-layout --set sim.level_obstacle_height=asset,roof
expect_output "bad obstacle height message" "sim.level_obstacle_height"

check "no subcommand" 2 "$navrl"
check "unknown subcommand" 2 "$navrl" frobnicate
check "unknown subcommand with --help" 2 "$navrl" frobnicate --help
expect_output "unknown subcommand named" "unknown subcommand 'frobnicate' of 'navrl'"
check "unknown nested subcommand with --help" 2 "$navrl" bench frobnicate --help
expect_output "unknown nested subcommand named" "unknown subcommand 'frobnicate' of 'navrl bench'"
check "known subcommand's positional argument" 1 "$navrl" log info "$tmp/not-a-log.db3"
check "unknown flag" 2 "$navrl" config --no-such-flag

# Configuration errors exit 2 and name the key, the value and what is allowed.
check "unknown key" 2 "$navrl" config --set dds.domian_id=1
expect_output "unknown key message" "unknown key 'dds.domian_id'"
check "wrong type" 2 "$navrl" config --set run.seed=abc
expect_output "wrong type message" "value 'abc' has the wrong type; expected an integer"
check "out of range" 2 "$navrl" config --set dds.domain_id=999
expect_output "out of range message" "expected an integer in [0, 232]"
printf 'dds:\n  profile: nowhere\n' >"$tmp/bad.yaml"
check "bad value in file" 2 "$navrl" config --config "$tmp/bad.yaml"
expect_output "bad value file named" "bad.yaml"
check "missing config file" 2 "$navrl" config --config "$tmp/absent.yaml"

# The effective config prints, saves and reloads.
check "config show" 0 "$navrl" config --set run.run_id=smoke --output "$tmp/eff.yaml"
expect_output "config shows override" 'run_id: "smoke"'
check "config reload" 0 "$navrl" config --config "$tmp/eff.yaml"
expect_output "config reload keeps value" 'run_id: "smoke"'
check "discovery flag" 0 "$navrl" config --discovery 127.0.0.1:11811
expect_output "discovery flag applied" 'discovery: "127.0.0.1:11811"'
check "deploy profile file" 0 "$navrl" config --dds-profile "$src/deploy/dds/local.xml"

# A short bench between two processes; the JSON has the documented keys.
check "bench dds" 0 "$navrl" bench dds --weights 3 --chunks 100 --frames 50 \
  --latency-samples 10 --json "$tmp/bench.json" --set run.run_id="smoke$$"
expect_output "bench table" "weights 6 MB"
for key in weights_mb_per_s weights_mb_per_s_default experience_chunks_per_s depth_frames_per_s; do
  if grep -q "\"$key\": [0-9]" "$tmp/bench.json"; then
    passes=$((passes + 1))
  else
    echo "FAIL bench json lacks $key"
    cat "$tmp/bench.json"
    failures=$((failures + 1))
  fi
done

# navrl render writes a depth PNG and a top-down PNG for a level and for a named layout.
check "render level" 0 "$navrl" render --set sim.level=3 --seed 2 -o "$tmp/render"
check "render layout" 0 "$navrl" render --preset thesis --set sim.layout=hard -o "$tmp/render"
check "render stereo" 0 "$navrl" render --set sim.layout=easy --set sim.depth_noise=stereo \
  -o "$tmp/render"
for png in level3_seed2_depth.png level3_seed2_topdown.png hard_depth.png hard_topdown.png \
  easy_depth.png easy_depth_clean.png; do
  if [ -s "$tmp/render/$png" ] && head -c 8 "$tmp/render/$png" | grep -q PNG; then
    passes=$((passes + 1))
  else
    echo "FAIL render did not write $png"
    failures=$((failures + 1))
  fi
done
check "render gaussian std without its model" 2 "$navrl" render --set sim.depth_noise_std=0.05
expect_output "depth noise std message" "sim.depth_noise=gaussian"
check "render unknown noise model" 2 "$navrl" render --set sim.depth_noise=kinect
expect_output "noise model message" "stereo"
check "render unknown layout" 2 "$navrl" render --set sim.layout=nowhere
expect_output "unknown layout lists names" "easy"
check "bad level" 2 "$navrl" render --set sim.level=8
expect_output "bad level range" "[0, 7]"

# A tiny bench sim; its JSON has the documented keys.
check "bench sim" 0 "$navrl" bench sim --envs 2 --steps 5 --json "$tmp/sim.json"
for key in render_fps_thesis steps_per_s_fast_rigid steps_per_s_thesis_rigid physics_ms_per_step; do
  if grep -q "\"$key\": [0-9]" "$tmp/sim.json"; then
    passes=$((passes + 1))
  else
    echo "FAIL bench sim json lacks $key"
    failures=$((failures + 1))
  fi
done

# A very short bench nets; its JSON has the documented keys.
check "bench nets" 0 "$navrl" bench nets --seconds 0.02 --json "$tmp/nets.json"
for key in encoder_fast_img_per_s_thesis encoder_torch_img_per_s_thesis encoder_fast_img_per_s_fast vae_train_img_per_s_fast vae_train_img_per_s_thesis vae_train_img_per_s_thesis_1core_fp32; do
  if grep -q "\"$key\": [0-9]" "$tmp/nets.json"; then passes=$((passes + 1)); else echo "FAIL bench nets json lacks $key"; failures=$((failures + 1)); fi
done

# A tiny bench e2e (navrl train with one actor, 3 iterations, the last one measured): every
# key is a finite number, the rates and the stages that always cost time are positive, and
# the actor's stages add up to its loop.
check "bench e2e" 0 "$navrl" bench e2e --preset fast --actors 1 --iterations 3 --json "$tmp/e2e.json"
expect_output "bench e2e table" "accepted env-steps/s"
stages="render physics env_other encoder policy dds wait other"
if json_holds "$tmp/e2e.json" "all(r[k] > 0 for k in ['env_steps_per_s', 'env_steps_per_s_per_core', 'learner_share', 'render_ms_per_step', 'physics_ms_per_step', 'env_other_ms_per_step', 'encoder_ms_per_step', 'policy_ms_per_step', 'dds_ms_per_step', 'actor_loop_ms_per_step', 'learner_update_ms_per_step']) and all(r[s + '_ms_per_step'] >= 0 for s in '$stages'.split()) and abs(sum(r[s + '_ms_per_step'] for s in '$stages'.split()) - r['actor_loop_ms_per_step']) < 1e-6 * r['actor_loop_ms_per_step'] and r['learner_share'] < 1 and r['actors'] == 1"; then
  passes=$((passes + 1))
else
  echo "FAIL bench e2e json"
  cat "$tmp/e2e.json"
  failures=$((failures + 1))
fi
check "bench e2e no actors" 2 "$navrl" bench e2e --actors 0
expect_output "bench e2e actors range" "--actors"
check "bench e2e nothing measured" 2 "$navrl" bench e2e --iterations 2 --warmup 2
expect_output "bench e2e warm-up named" "need warmup < iterations"

# navrl dataset (two worker processes) then navrl vae-train on it, then --resume.
check "dataset" 0 "$navrl" dataset --frames 96 --workers 2 --levels 3,5 -o "$tmp/ds/depth.h5"
expect_output "dataset summary" "96 frames of 128x72"
check "vae-train" 0 "$navrl" vae-train --data "$tmp/ds/depth.h5" -o "$tmp/vae" \
  --set vae.epochs=1 --set vae.batch_size=16
for f in losses.csv losses.png reconstructions.png vae_checkpoint.bin vae_encoder.blob config.yaml; do
  if [ -s "$tmp/vae/$f" ]; then passes=$((passes + 1)); else echo "FAIL vae-train lacks $f"; failures=$((failures + 1)); fi
done
check "vae-train resume" 0 "$navrl" vae-train --data "$tmp/ds/depth.h5" -o "$tmp/vae" --resume \
  --set vae.epochs=2 --set vae.batch_size=16
expect_output "resumed" "resumed at epoch 1"
expect_output "vae-train names its precision" "training steps (vae.precision auto)"
check "vae-train with an unknown precision" 2 "$navrl" vae-train --data "$tmp/ds/depth.h5" \
  -o "$tmp/vae3" --set vae.precision=fp16
expect_output "vae precision choices" "auto, fp32, bf16"
if [ "$(wc -l < "$tmp/vae/losses.csv")" -eq 3 ]; then passes=$((passes + 1)); else echo "FAIL resume did not add one epoch"; failures=$((failures + 1)); fi
head -c 1000 "$tmp/ds/depth.h5" > "$tmp/ds/cut.h5"
check "truncated dataset" 1 "$navrl" vae-train --data "$tmp/ds/cut.h5" -o "$tmp/vae2"
expect_output "truncated named" "cut.h5"

echo "cli_smoke: $passes passed, $failures failed"
[ "$failures" -eq 0 ]
