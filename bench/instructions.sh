#!/usr/bin/env bash
# Instructions per step, counted by callgrind: a figure that does not depend
# on the machine's load (the criterion medians of bench/run.sh do). For each
# specimen, one 40 s closed loop of the packaged FMUs (bench/src/bin/closed_loop.rs,
# DOB on); one 40 s run of Plant::step alone (bench/src/bin/plant_loop.rs), fixed
# and with steps drawn from [0.1, 0.2] ms; and the plant FMU's fmi2DoStep alone
# from 1 s into the closed loop, fixed and with random steps (the harness
# restores the state every 30 s of simulated time, which empties the plant's
# caches: the count includes filling them, about 130 exponentials, each time).
# For the Specimen FMU's ten-storey building, ShearBuilding::step alone
# (bench/src/bin/building_loop.rs), linear over 40 s, Bouc–Wen over 4 s (its
# steps cut at velocity reversals are the costly ones); random steps once the
# quanta are filled.
# Needs valgrind; writes target/bench/instructions.json, which
# bench/summarize.py adds to the table.
#
#   bench/instructions.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
command -v valgrind >/dev/null || { echo "bench/instructions.sh: valgrind not found; skipped" >&2; exit 0; }
target=$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')
cargo build --profile profiling -p bench --bin closed_loop --bin plant_loop --bin building_loop
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
steps=200000
count() { # name, binary, args... -> instructions inside the binary's `steps` function
    local name=$1 bin=$2
    shift 2
    valgrind --tool=callgrind --callgrind-out-file="$work/$name.out" --collect-atstart=no \
        --toggle-collect="*${bin}*steps*" "$target/profiling/$bin" "$@" >/dev/null 2>&1
    callgrind_annotate "$work/$name.out" 2>/dev/null | awk '/PROGRAM TOTALS/ {gsub(",", "", $1); print $1}'
}
json="{"
sep=""
for s in none linear-6.6Hz degrading bouc-wen energy-degrading external; do
    loop=$(count "loop-$s" closed_loop "$s" dob "$steps")
    plant=$(count "plant-$s" plant_loop "$s" 40 1)
    random=$(count "random-$s" plant_loop "$s" 40 1 random)
    dostep=$(count "dostep-$s" closed_loop "$s" dob "$steps" plant)
    dostep_random=$(count "dostep-random-$s" closed_loop "$s" dob "$steps" plant-random)
    echo "$s: closed loop $((loop / steps)), Plant::step $((plant / steps)), with random steps $((random / steps));" \
        "plant fmi2DoStep $((dostep / steps)), with random steps $((dostep_random / steps)) instructions per step"
    json+="$sep\"$s\": {\"closed_loop\": $((loop / steps)), \"plant_step\": $((plant / steps)), \"plant_step_random\": $((random / steps)),"
    json+=" \"plant_dostep\": $((dostep / steps)), \"plant_dostep_random\": $((dostep_random / steps))}"
    sep=", "
done
for s in linear bouc-wen; do
    seconds=$([ "$s" = linear ] && echo 40 || echo 4)
    n=$((seconds * 5000))
    fixed=$(count "building-$s" building_loop "$s" "$seconds" 1)
    # Random steps with the quanta filled first: a second pass less the first
    # (a pass keeps the building's cache). Filling them is a large part of a
    # 4 s run, but not of a test's 40 s.
    once=$(count "building-random-$s" building_loop "$s" "$seconds" 1 random)
    twice=$(count "building-random2-$s" building_loop "$s" "$seconds" 2 random)
    random=$((twice - once))
    echo "building, $s storeys: ShearBuilding::step $((fixed / n)), with random steps $((random / n)) instructions per step"
    json+="$sep\"building-$s\": {\"building_step\": $((fixed / n)), \"building_step_random\": $((random / n))}"
    sep=", "
done
json+="}"
mkdir -p "$target/bench"
echo "$json" > "$target/bench/instructions.json"
echo "written $target/bench/instructions.json"
