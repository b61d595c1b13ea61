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
  libopenimageio-dev openimageio-tools libglm-dev libcgal-dev libgmp-dev libmpfr-dev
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
)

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
stamp=".venv/.strata-packages"
wanted="${PIP_PACKAGES[*]}"
if [ ! -x .venv/bin/python ] || [ "$(cat "$stamp" 2>/dev/null)" != "$wanted" ]; then
  echo "setup: preparing the Python venv (.venv): ${wanted}"
  [ -x .venv/bin/python ] || "$python311" -m venv .venv
  .venv/bin/python -m pip install -q --disable-pip-version-check "${PIP_PACKAGES[@]}"
  echo "$wanted" > "$stamp"
fi

# configure once, then build (incremental)
build_dir=${STRATA_BUILD_DIR:-build}
if [ ! -f "$build_dir/build.ninja" ]; then
  cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE="$python311"
fi
cmake --build "$build_dir"
