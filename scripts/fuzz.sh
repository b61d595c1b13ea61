#!/usr/bin/env bash
# Builds the libFuzzer targets with clang into build-fuzz/ and runs them.
#
#   scripts/fuzz.sh [SECONDS] [TARGET ...]   a campaign: each target for SECONDS (default 60)
#   scripts/fuzz.sh --smoke [SECONDS]        make test's smoke: each target SECONDS (default 30)
#                                            over its committed corpus; exit 1 on any finding
#   scripts/fuzz.sh --merge [TARGET ...]     add to the committed corpus what the campaigns
#                                            found that reaches new coverage (libFuzzer -merge=1)
#   e.g. scripts/fuzz.sh 30 fuzz_clip fuzz_render
#        STRATA_FUZZ_RUNS=1000000 scripts/fuzz.sh 7200 fuzz_clip   (stop at 10^6 executions)
#
# Targets run one after another, one process each (-rss_limit_mb=4096, -timeout=10 s per input,
# -max_len per target, see max_len_of). The committed corpus of a target is
# tests/fuzz/corpus/<target>/ (its inputs, and every input that ever crashed it; a merge only
# adds, so a committed input is never dropped; tests/fuzz/make_corpus.py made its first seeds
# from the test fixtures). A campaign reads it and writes what it finds to
# build-fuzz/corpus/<target>/; --merge folds that back in.
# Findings (crash-*, leak-*, timeout-*, oom-*) land in build-fuzz/findings/<target>/. The summary
# (target, seconds, executions, exec/s, libFuzzer's final cov and ft, findings, corpus size) is
# printed and written to build-fuzz/fuzz-summary.txt; a finding makes the script exit 1. With
# STRATA_FUZZ_RESULTS=FILE it also writes {"passed", "failed", "skipped"} there (one per target);
# STRATA_FUZZ_SUMMARY=FILE puts the summary elsewhere (two campaigns side by side).
# Reproduce one: build-fuzz/<target> build-fuzz/findings/<target>/crash-...
set -euo pipefail
cd "$(dirname "$0")/.."
MODE=campaign
case "${1:-}" in
  --smoke) MODE=smoke; shift ;;
  --merge) MODE=merge; shift ;;
esac
if [ "$MODE" = merge ]; then
  SECONDS_EACH=0
else
  SECONDS_EACH=${1:-$([ "$MODE" = smoke ] && echo 30 || echo 60)}
  shift || true
fi
BUILD=${STRATA_FUZZ_BUILD_DIR:-build-fuzz}
JOBS=${STRATA_FUZZ_JOBS:-2}
RUNS=${STRATA_FUZZ_RUNS:--1}
COMMITTED=tests/fuzz/corpus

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

# The file readers' inputs are small images and RTI/volume files (the seeds are 8 x 8 images and
# 2 x 2 RTIs); the structured targets consume at most a few kB (their meshes and maps are capped
# in the target). Longer inputs only make each execution slower.
max_len_of() {
  case "$1" in
    fuzz_image_read|fuzz_volume_read|fuzz_rti_read) echo 4096 ;;
    *) echo 8192 ;;
  esac
}

export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:allocator_may_return_null=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

if [ "$MODE" = merge ]; then
  for target in "${targets[@]}"; do
    mkdir -p "$COMMITTED/$target" "$BUILD/corpus/$target" "$BUILD/merged"
    before=$(ls "$COMMITTED/$target" | wc -l)
    # into the committed folder itself: libFuzzer copies there only the inputs of the other folder
    # that reach features the committed ones do not, and never removes one (the inputs of old
    # findings stay, whatever their coverage today)
    "$BUILD/$target" -merge=1 -rss_limit_mb=4096 -timeout=30 -max_len="$(max_len_of "$target")" \
      "$COMMITTED/$target" "$BUILD/corpus/$target" >"$BUILD/merged/$target.log" 2>&1
    after=$(ls "$COMMITTED/$target" | wc -l)
    printf '%-24s %6s files (+%s) %8s\n' "$target" "$after" "$((after - before))" \
      "$(du -sh --apparent-size "$COMMITTED/$target" | cut -f1)"
  done
  exit 0
fi

summary=${STRATA_FUZZ_SUMMARY:-$BUILD/fuzz-summary.txt}
mkdir -p "$BUILD"
printf '%-24s %8s %12s %8s %6s %7s %9s %8s\n' target seconds executions exec/s cov ft findings corpus | tee "$summary"
found_any=0 passed=0 failed=0
for target in "${targets[@]}"; do
  findings="$BUILD/findings/$target" log="$BUILD/logs/$target.log"
  if [ "$MODE" = smoke ]; then
    # the smoke writes nothing into the repository: new inputs go to a scratch folder
    corpus="$BUILD/smoke/$target" log="$BUILD/logs/$target.smoke.log"
    rm -rf "$corpus"
    timeout=25  # a loaded test machine must not turn a slow input into a finding
  else
    corpus="$BUILD/corpus/$target"
    timeout=10
  fi
  mkdir -p "$corpus" "$findings" "$(dirname "$log")" "$COMMITTED/$target"
  before=$(find "$findings" -type f | wc -l)
  started=$(date +%s)
  # -fork would use more cores than we have; one process, stop at the first finding
  "$BUILD/$target" -max_total_time="$SECONDS_EACH" -runs="$RUNS" -rss_limit_mb=4096 -timeout="$timeout" \
    -max_len="$(max_len_of "$target")" -print_final_stats=1 -artifact_prefix="$findings/" \
    "$corpus" "$COMMITTED/$target" >"$log" 2>&1 && code=0 || code=$?
  elapsed=$(( $(date +%s) - started ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -n 1 || true)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -n 1 || true)
  # libFuzzer's last status line (DONE, or the last one before a finding): cov: N ft: N
  status_line=$(grep -E '^#[0-9]+.*cov: [0-9]+ ft: [0-9]+' "$log" | tail -n 1 || true)
  cov=$(sed -nE 's/.*cov: ([0-9]+).*/\1/p' <<<"$status_line")
  ft=$(sed -nE 's/.*ft: ([0-9]+).*/\1/p' <<<"$status_line")
  after=$(find "$findings" -type f | wc -l)
  new=$(( after - before ))
  # a finding, or a target that did not run to its end (it could not start, or died untold)
  if [ "$new" -gt 0 ] || [ "$code" -ne 0 ] || [ -z "$execs" ]; then
    found_any=1 failed=$((failed + 1))
  else
    passed=$((passed + 1))
  fi
  printf '%-24s %8s %12s %8s %6s %7s %9s %8s\n' "$target" "$elapsed" "${execs:-?}" "${rate:-?}" "${cov:-?}" \
    "${ft:-?}" "$new" "$(find "$corpus" "$COMMITTED/$target" -type f | wc -l)" | tee -a "$summary"
  [ "$code" -ne 0 ] && [ "$new" -eq 0 ] && echo "fuzz.sh: $target exited $code: see $log" >&2
done
[ "$MODE" = smoke ] && rm -rf "$BUILD/smoke"
if [ -n "${STRATA_FUZZ_RESULTS:-}" ]; then
  printf '{"passed": %d, "failed": %d, "skipped": 0}\n' "$passed" "$failed" >"$STRATA_FUZZ_RESULTS"
fi
echo "fuzz.sh: logs in $BUILD/logs/, findings in $BUILD/findings/"
exit $found_any
