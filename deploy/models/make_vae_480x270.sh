#!/usr/bin/env bash
# Makes the thesis preset's reference VAE (deploy/models/vae_480x270.blob, issue #19) again,
# or goes on with it: 10 epochs over 53,200 frames take ~4.7 h on 2 cores, longer than one
# sitting, so each sitting resumes from the last epoch's checkpoint. The committed blob was
# made this way in three sittings (deploy/models/README.md).
#
#   bash deploy/models/make_vae_480x270.sh [WORK_DIR]        (default runs/vae480)
#
# 1. The datasets: `navrl dataset` is deterministic (seeded workers, merged in order, no
#    HDF5 object times), so they are made again on a fresh machine and checked against the
#    sha256 recorded below. A mismatch stops the script: training on other frames would not
#    be the run deploy/models/README.md describes.
# 2. `navrl vae-train`, resumed (--resume) from WORK_DIR/vae, or, on a fresh machine, from the
#    committed checkpoint of the last finished epoch (vae_480x270.partial/, split in pieces
#    under 50 MB) while the reference is being made, else from epoch 1. Ctrl-C stops it
#    cleanly; the interrupted epoch is repeated on resume.
# 3. After the last epoch: WORK_DIR/vae/vae_model.blob is the blob (vae_480x270.blob).
#
# Env: NAVRL (default build/bin/navrl). Needs ~16 GB of memory (vae.max_memory_mb=14000).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
navrl=${NAVRL:-$root/build/bin/navrl}
work=${1:-$root/runs/vae480}
partial=$root/deploy/models/vae_480x270.partial
epochs=10

# sha256 of the files `navrl dataset` writes (commit 53e0417 and later).
declare -A expected=(
  [depth.h5]=c76d2d45d8693781fa4c1d4781987fef4acc97cb07e1caf1061b639ca8334834
  [depth_seed2.h5]=17323530e1c1be1e1da53ca3fdb88b1c24ecf0386d7b4c295de927cf1b45e7a9
)

if [ ! -x "$navrl" ]; then
  echo "make_vae_480x270: no navrl binary at $navrl (bash deploy/build.sh makes it)" >&2
  exit 1
fi
mkdir -p "$work"
make_data() {  # FILE FRAMES [navrl args...]
  local file=$1 frames=$2
  shift 2
  if [ ! -f "$work/$file" ]; then
    "$navrl" dataset --preset thesis --frames "$frames" --workers 2 -o "$work/$file" "$@"
  fi
  local got
  got=$(sha256sum "$work/$file" | cut -d' ' -f1)
  if [ "$got" != "${expected[$file]}" ]; then
    echo "make_vae_480x270: $work/$file has sha256 $got, expected ${expected[$file]}" >&2
    echo "  (another navrl version writes other frames; see deploy/models/README.md)" >&2
    exit 1
  fi
  echo "make_vae_480x270: $file checked ($got)"
}
make_data depth.h5 50000
make_data depth_seed2.h5 3200 --set run.seed=2

resume=()
if [ -f "$work/vae/vae_checkpoint.bin" ]; then
  resume=(--resume)
elif [ -d "$partial" ]; then
  mkdir -p "$work/vae"
  cat "$partial"/vae_checkpoint.bin.part-* > "$work/vae/vae_checkpoint.bin"
  got=$(sha256sum "$work/vae/vae_checkpoint.bin" | cut -d' ' -f1)
  if [ "$got" != "$(cut -d' ' -f1 "$partial/vae_checkpoint.bin.sha256")" ]; then
    echo "make_vae_480x270: the reassembled checkpoint has sha256 $got, expected" \
      "$(cut -d' ' -f1 "$partial/vae_checkpoint.bin.sha256")" >&2
    exit 1
  fi
  cp "$partial/losses.csv" "$work/vae/losses.csv"
  echo "make_vae_480x270: resuming from the committed checkpoint" \
    "($(($(wc -l < "$work/vae/losses.csv") - 1)) epochs done)"
  resume=(--resume)
fi

cd "$root"
"$navrl" vae-train --preset thesis --data "$work/depth.h5" "$work/depth_seed2.h5" \
  -o "$work/vae" "${resume[@]}" --set vae.epochs=$epochs --set vae.max_memory_mb=14000 \
  --set vae.test_fraction=0.05
