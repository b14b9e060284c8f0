#!/bin/sh
# Every number of the recognition table (README, docs/measurements.md), in one go (about 30 min of one core on the
# lab VM). Builds the trials (physics) once, then scores them offline. Usage:
#   scripts/zoo_measure.sh OUT_DIR [WORKERS]
set -e
out=${1:?usage: scripts/zoo_measure.sh OUT_DIR [WORKERS]}
workers=${2:-2}
mkdir -p "$out"
[ -f "$out/zoo.sqlite" ] || python -m harness.zoo_bench build --db "$out/zoo.sqlite" --seeds 2 --grasps 3 \
    --workers "$workers" > "$out/zoo_build.json"
[ -f "$out/t2.sqlite" ] || python -m harness.zoo_bench build --db "$out/t2.sqlite" --seeds 20 --grasps 1 \
    --workers "$workers" --only cylinder,ellipse,object-1 > "$out/t2_build.json"
python -m harness.zoo_bench evaluate --db "$out/zoo.sqlite" --grasps 1,2,3 > "$out/zoo.json"
python -m harness.zoo_bench evaluate --db "$out/t2.sqlite" --grasps 1 > "$out/t2_table2_enrolled.json"
python -m harness.zoo_bench evaluate --db "$out/t2.sqlite" --grasps 1 --models "$out/zoo.sqlite" > "$out/t2_zoo_enrolled.json"
harness nightly --objects cylinder,ellipse,object-1 --noise high --seeds 10 --workers "$workers" \
    --db "$out/nightly.sqlite" --out "$out/nightly" > "$out/nightly.txt" 2>&1 || true
harness bench --only match --json > "$out/bench_match.json"
