#!/usr/bin/env bash
# Builds the libFuzzer targets with clang into build-fuzz/ and runs each for a bounded time.
#
#   scripts/fuzz.sh [SECONDS] [TARGET ...]     default: 60 seconds each, every target
#   e.g. scripts/fuzz.sh 30 fuzz_clip fuzz_render
#
# Targets run one after another, one process each (-rss_limit_mb=4096, -timeout=10 s per
# input). Corpora grow in build-fuzz/corpus/<target>/ (seeded by tests/fuzz/make_corpus.py from
# the test fixtures), findings (crash-*, leak-*, timeout-*, oom-*) land in
# build-fuzz/findings/<target>/. The summary (target, seconds, executions, findings) is printed
# and written to build-fuzz/fuzz-summary.txt; a finding makes the script exit 1.
# Reproduce one: build-fuzz/<target> build-fuzz/findings/<target>/crash-...
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-60}
shift || true
BUILD=${STRATA_FUZZ_BUILD_DIR:-build-fuzz}
JOBS=${STRATA_FUZZ_JOBS:-2}

if ! command -v clang++ >/dev/null; then
  echo "fuzz.sh: needs clang and its libFuzzer runtime: apt-get install clang libclang-rt-14-dev" >&2
  exit 2
fi
if [ ! -f "$BUILD/build.ninja" ]; then
  CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSTRATA_BUILD_FUZZ=ON -DSTRATA_BUILD_TESTS=OFF >/dev/null
fi
cmake --build "$BUILD" --target fuzz -j "$JOBS"

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for src in tests/fuzz/fuzz_*.cpp; do targets+=("$(basename "$src" .cpp)"); done
fi
python3 tests/fuzz/make_corpus.py "$BUILD/seeds" >/dev/null

export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:allocator_may_return_null=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
summary="$BUILD/fuzz-summary.txt"
printf '%-24s %8s %12s %9s %8s\n' target seconds executions findings corpus | tee "$summary"
found_any=0
for target in "${targets[@]}"; do
  corpus="$BUILD/corpus/$target" findings="$BUILD/findings/$target" log="$BUILD/logs/$target.log"
  mkdir -p "$corpus" "$findings" "$(dirname "$log")"
  seeds=()
  [ -d "$BUILD/seeds/$target" ] && seeds=("$BUILD/seeds/$target")
  before=$(find "$findings" -type f | wc -l)
  started=$(date +%s)
  # -fork would use more cores than we have; one process, stop at the first finding
  # OpenImageIO is not built with frame pointers: a full unwind lets lsan.supp match its leak
  unwind=""
  case "$target" in fuzz_image_read|fuzz_volume_read|fuzz_rti_read) unwind=":fast_unwind_on_malloc=0" ;; esac
  ASAN_OPTIONS="$ASAN_OPTIONS$unwind" \
  "$BUILD/$target" -max_total_time="$SECONDS_EACH" -rss_limit_mb=4096 -timeout=10 -max_len=65536 \
    -print_final_stats=1 -artifact_prefix="$findings/" "$corpus" "${seeds[@]}" >"$log" 2>&1 || true
  elapsed=$(( $(date +%s) - started ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -n 1)
  after=$(find "$findings" -type f | wc -l)
  new=$(( after - before ))
  [ "$new" -gt 0 ] && found_any=1
  printf '%-24s %8s %12s %9s %8s\n' "$target" "$elapsed" "${execs:-?}" "$new" "$(ls "$corpus" | wc -l)" | tee -a "$summary"
done
echo "fuzz.sh: logs in $BUILD/logs/, findings in $BUILD/findings/"
exit $found_any
