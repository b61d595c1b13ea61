#!/usr/bin/env bash
# Strata's one set-up step, run by `make demo` and `make test` (and so by CI on a fresh clone):
# installs the Debian and PyPI packages the project needs, then configures and builds.
# Idempotent: what is already there is not installed again; a second run only rebuilds.
set -euo pipefail
cd "$(dirname "$0")/.."

# Debian packages: toolchain, the core's libraries, Blender 3.4 + a virtual X server for the
# viewport tests, and the third-party programs the tests check our files with.
APT_PACKAGES=(
  build-essential ninja-build pkg-config python3-dev python3-venv
  clang  # make test builds the core and its C++ tests with clang too (build-clang/)
  libclang-rt-14-dev  # libFuzzer and the sanitizer runtimes of clang: make test's fuzz smoke (build-fuzz/)
  libfmt-dev libimath-dev libglm-dev libcgal-dev libgmp-dev libmpfr-dev  # OpenImageIO: see .deps below
  openimageio-tools  # tests only: oiiotool and idiff check our images
  lib3mf-dev libzip-dev zlib1g-dev libgtest-dev libgmock-dev libbenchmark-dev libembree-dev
  nlohmann-json3-dev  # JSON (report.json, relight's info.json), header-only
  locales  # tests only: a comma-decimal locale (de_DE.UTF-8) for the JSON tests, generated below
  blender xvfb xauth libgl1-mesa-dri
  admesh cura-engine cura  # print export tests: STL checks, CuraEngine slicing with cura's fdmprinter definition
  unzip python3-savitar  # print export tests: the 3MF checked by unzip -t and by Cura's 3MF reader
  xdotool  # make figures: clicks the Strata tab of the sidebar (Blender 3.4 has no API for it)
  python3-numpy  # tests only (the add-on never imports it): million-pixel image comparisons in Blender 3.4
  python3-jsonschema  # tests only: the Blender 3.4 run checks docs/manifest.schema.json against the manifest cases
  python3-openvdb  # tests only: OpenVDB's own writer makes the real .vdb phantoms for Blender 3.4 (bpy 4.5 bundles one)
)
# PyPI packages for the project venv (.venv): Blender 4.5 LTS as a module for the second test
# run, matplotlib for the benchmark plots of docs/figures/
PIP_PACKAGES=(
  "bpy==4.5.*"
  "matplotlib==3.9.*"
  "scikit-build-core==0.11.*"  # lets pip fetch OpenImageIO's source distribution without building it
)
# OpenImageIO: the unmodified library of its PyPI wheel (manylinux_2_28, every codec linked in)
# ships inside the add-on's zip; the module is compiled against the same release's headers, from
# its source distribution (the wheel has none). See docs/packaging.md.
OIIO_VERSION=3.2.2.0

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

missing=()
for package in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${missing[*]}"
  as_root apt-get update -qq
  DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# the JSON tests write and read under a comma-decimal LC_NUMERIC: generate that locale once
if ! locale -a 2>/dev/null | grep -qi '^de_DE\.utf-\?8$'; then
  echo "setup: generating the de_DE.UTF-8 locale (JSON tests)"
  as_root sed -i 's/^# *\(de_DE.UTF-8 UTF-8\)/\1/' /etc/locale.gen
  grep -q '^de_DE.UTF-8 UTF-8' /etc/locale.gen || echo 'de_DE.UTF-8 UTF-8' | as_root tee -a /etc/locale.gen >/dev/null
  as_root locale-gen >/dev/null
fi

# cmake >= 3.20 (Debian's is 3.25; the pip one works too)
command -v cmake >/dev/null || DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -q cmake

# the venv must be CPython 3.11: bpy 4.5 is built for it, and so is the abi3 module's minimum
python311=""
for candidate in python3.11 python3 /usr/bin/python3.11; do
  if command -v "$candidate" >/dev/null && "$candidate" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
    python311=$(command -v "$candidate"); break
  fi
done
[ -n "$python311" ] || { echo "setup: CPython 3.11 is needed (apt-get install python3.11 python3.11-venv)" >&2; exit 1; }
# make_venv DIR PYTHON PACKAGE...: DIR is a venv of PYTHON holding exactly these pip requirements;
# a stamp file records them, so a second run installs nothing
make_venv() {
  local dir=$1 python=$2; shift 2
  local stamp="$dir/.strata-packages" wanted="$*"
  if [ ! -x "$dir/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$wanted" ]; then
    echo "setup: preparing the Python venv ($dir): ${wanted}"
    [ -x "$dir/bin/python" ] || "$python" -m venv "$dir"
    "$dir/bin/python" -m pip install -q --disable-pip-version-check "$@"
    echo "$wanted" > "$stamp"
  fi
}
make_venv .venv "$python311" "${PIP_PACKAGES[@]}"

# The Blender matrix of scripts/run_tests.py: one venv per other bpy module. 4.2 LTS and 5.0 are
# the newest for CPython 3.11; the 5.1+ modules are built for CPython 3.13 only.
make_venv .venv-bpy42 "$python311" "bpy==4.2.*"
make_venv .venv-bpy50 "$python311" "bpy==5.0.*"
# a CPython 3.13 found by path (pyenv's shims would pick a version by the current folder)
python313=""
for candidate in /usr/bin/python3.13 /usr/local/bin/python3.13 \
                 "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.13*/bin/python3.13; do
  if [ -x "$candidate" ] && "$candidate" -c 'import sys, venv; sys.exit(sys.version_info[:2] != (3, 13))' 2>/dev/null; then
    python313=$candidate; break
  fi
done
if [ -n "$python313" ]; then
  make_venv .venv-bpy5x "$python313" "bpy==5.3.*"
else
  echo "setup: skipped: no CPython 3.13 (the bpy 5.1+ run of the Blender matrix needs one)"
fi

# .deps/openimageio-<version>/: wheel/ (the wheel, unpacked: OpenImageIO/lib/*.so*, licences)
# and src/ (the source distribution, unpacked: src/include/OpenImageIO/*.h)
oiio=".deps/openimageio-$OIIO_VERSION"
if [ ! -f "$oiio/.complete" ]; then
  echo "setup: fetching OpenImageIO $OIIO_VERSION (PyPI wheel and source distribution) into $oiio"
  rm -rf "$oiio" && mkdir -p "$oiio/download"
  .venv/bin/python -m pip download -q --disable-pip-version-check --no-deps --only-binary=:all: \
    --platform manylinux_2_28_x86_64 --python-version 3.11 --implementation cp \
    "openimageio==$OIIO_VERSION" -d "$oiio/download"
  .venv/bin/python -m pip download -q --disable-pip-version-check --no-deps --no-binary=:all: \
    --no-build-isolation "openimageio==$OIIO_VERSION" -d "$oiio/download"
  .venv/bin/python -m zipfile -e "$oiio"/download/openimageio-*.whl "$oiio/wheel"
  mkdir -p "$oiio/src" && tar xzf "$oiio"/download/openimageio-*.tar.gz -C "$oiio/src" --strip-components=1
  touch "$oiio/.complete"
fi

# configure once, then build (incremental)
build_dir=${STRATA_BUILD_DIR:-build}
if [ ! -f "$build_dir/build.ninja" ]; then
  cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE="$python311"
fi
cmake --build "$build_dir"
