#!/usr/bin/env bash
# ASan + UBSan build of the core, the Python binding and the C++ tests (build-asan/), then CTest.
#
#   scripts/sanitize.sh            build + every C++ test under the sanitizers
#   scripts/sanitize.sh --blender  also run tests/blender/ once in Blender 3.4 and in the bpy 4.5
#                                  module against the sanitized module, with the ASan runtime
#                                  preloaded (LD_PRELOAD)
#
# Any sanitizer report fails the run: UBSan is built with -fno-sanitize-recover, ASan aborts on
# the first error. Leak checking is off: OpenImageIO 2.4 leaks a few bytes per unreadable file
# (docs/hardening.md), which would fail the bad-file tests, and Blender's own allocations at
# exit are not ours to judge. The fuzz targets check leaks, with that one suppressed.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${STRATA_ASAN_BUILD_DIR:-build-asan}
JOBS=${STRATA_ASAN_JOBS:-2}
blender=0
for arg in "$@"; do
  case "$arg" in
    --blender) blender=1 ;;
    *) echo "sanitize.sh: unknown argument $arg" >&2; exit 2 ;;
  esac
done

# RelWithDebInfo: -O2 keeps the run short, -g gives the reports file:line
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTRATA_SANITIZE=ON \
      -DSTRATA_BUILD_TESTS=ON -DSTRATA_BUILD_BENCH=OFF >/dev/null
cmake --build "$BUILD" -j "$JOBS"

export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=0:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
junit=()
[ -n "${STRATA_ASAN_JUNIT:-}" ] && junit=(--output-junit "$STRATA_ASAN_JUNIT")  # scripts/run_tests.py reads it
ctest --test-dir "$BUILD" -j "$JOBS" --output-on-failure --timeout 900 "${junit[@]}"

if [ "$blender" = 1 ]; then
  # the module is built with the compiler's ASan; Blender itself is not, so the runtime must be
  # the first library loaded (LD_PRELOAD) for the module's instrumented code to work
  runtime=$(${CXX:-c++} -print-file-name=libasan.so)
  ubsan=$(${CXX:-c++} -print-file-name=libubsan.so)
  ASAN_OPTIONS=abort_on_error=1:detect_leaks=0:verify_asan_link_order=0 \
  LD_PRELOAD="$runtime $ubsan" \
    blender --background --factory-startup --python-exit-code 1 --python tests/blender/runner.py -- \
            --build "$BUILD" --results "$BUILD/blender-asan.json"
  if [ -x .venv/bin/python ]; then  # the bpy 4.5 module, the same way
    ASAN_OPTIONS=abort_on_error=1:detect_leaks=0:verify_asan_link_order=0 \
    LD_PRELOAD="$runtime $ubsan" \
      .venv/bin/python tests/blender/runner.py --build "$BUILD" --results "$BUILD/bpy45-asan.json"
  fi
fi
