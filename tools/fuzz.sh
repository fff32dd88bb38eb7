#!/usr/bin/env bash
# Builds the libFuzzer harnesses (cpp/fuzz/) with clang, ASan and UBSan in build/fuzz, seeds them
# with every PointCloud2 layout the tests know (tools/fuzz_seeds.py) and runs each for SECONDS
# (default 15), or only the harnesses named after it. Any crash, sanitizer report or escaped exception fails; its input is kept in
# build/fuzz/findings/. The corpus grows across runs in build/fuzz/corpus/.
#   bash tools/fuzz.sh [SECONDS [pointcloud2|pillarizer ...]]
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-15}
HARNESSES=("${@:2}")
[ ${#HARNESSES[@]} -gt 0 ] || HARNESSES=(pointcloud2 pillarizer)
BUILD=build/fuzz
command -v clang++ >/dev/null || { echo "fuzz: clang++ not found (make setup installs clang and libclang-rt-dev)" >&2; exit 1; }
cmake -S . -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAD_BUILD_FUZZERS=ON \
  -DCAD_BUILD_PYTHON=OFF >/dev/null
cmake --build "$BUILD" -j2 --target fuzz_pointcloud2 fuzz_pillarizer
build/venv/bin/python tools/fuzz_seeds.py "$BUILD/seeds"
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
for harness in "${HARNESSES[@]}"; do
  mkdir -p "$BUILD/corpus/$harness" "$BUILD/findings/$harness"
  echo "[fuzz] $harness for ${SECONDS_EACH} s"
  log="$BUILD/$harness.log"
  if ! "$BUILD/fuzz_$harness" -max_total_time="$SECONDS_EACH" -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$BUILD/findings/$harness/" "$BUILD/corpus/$harness" "$BUILD/seeds/$harness" >"$log" 2>&1; then
    tail -40 "$log" >&2
    echo "[fuzz] $harness FAILED: the input is in $BUILD/findings/$harness/" >&2
    exit 1
  fi
  grep -E "^(Done|stat::number_of_executed_units)" "$log"
done
