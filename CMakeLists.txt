cmake_minimum_required(VERSION 3.20)
if(POLICY CMP0167)
  set(CMAKE_POLICY_DEFAULT_CMP0167 OLD)  # CGAL 5.5 still finds Boost through FindBoost
endif()

# the extension manifest is the one place the version is written
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/blender_manifest.toml" _strata_version_line
     REGEX "^version *= *\"[0-9]+\\.[0-9]+\\.[0-9]+\"")
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" STRATA_VERSION "${_strata_version_line}")
if(NOT STRATA_VERSION)
  message(FATAL_ERROR "blender_manifest.toml has no 'version = \"X.Y.Z\"' line")
endif()

project(strata VERSION ${STRATA_VERSION} LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(STRATA_BUILD_TESTS "Build the GoogleTest unit tests" ON)
option(STRATA_BUILD_BENCH "Build the Google Benchmark programs" OFF)
option(STRATA_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

set(STRATA_WARNINGS -Wall -Wextra -Wshadow)
# the renderer's 8-lane vector helpers (native/src/render/lanes.hpp) are inline only: GCC's and
# clang's notes that passing 32-byte vectors without AVX would change the calling convention
# concern no real call (and GCC emits some of them where a #pragma cannot silence them)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  list(APPEND STRATA_WARNINGS -Wno-psabi)
endif()
if(STRATA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- dependencies: each missing one stops configure with the package that provides it
function(strata_require found what debian_package)
  if(NOT ${found})
    message(FATAL_ERROR "Strata needs ${what}: install it with `apt-get install ${debian_package}` "
                        "(or run scripts/setup.sh, which installs every dependency)")
  endif()
endfunction()

find_package(Threads REQUIRED)
find_package(Python3 3.11 COMPONENTS Interpreter Development.Module)
strata_require(Python3_Development.Module_FOUND "the CPython 3.11+ headers" "python3-dev")
# OpenImageIO: the library of its PyPI wheel, unmodified, shipped in the add-on's lib/ (it is
# self-contained: manylinux_2_28, its codecs linked in, its symbols in OpenImageIO::v3_2, apart
# from the OpenImageIO 3.0 that Blender bundles), compiled against the same release's headers from
# its source distribution. scripts/setup.sh unpacks both into .deps/ (docs/packaging.md).
set(STRATA_OIIO_VERSION 3.2.2.0)
set(STRATA_OIIO_DIR "${CMAKE_CURRENT_SOURCE_DIR}/.deps/openimageio-${STRATA_OIIO_VERSION}" CACHE PATH
    "OpenImageIO's unpacked wheel (wheel/) and source distribution (src/)")
string(REGEX MATCH "^[0-9]+\\.[0-9]+\\.[0-9]+" STRATA_OIIO_SOVERSION "${STRATA_OIIO_VERSION}")  # 3.2.2
set(STRATA_OIIO_LIBRARIES "${STRATA_OIIO_DIR}/wheel/OpenImageIO/lib/libOpenImageIO.so.${STRATA_OIIO_SOVERSION}"
                          "${STRATA_OIIO_DIR}/wheel/OpenImageIO/lib/libOpenImageIO_Util.so.${STRATA_OIIO_SOVERSION}")
set(_oiio_headers "${STRATA_OIIO_DIR}/src/src/include")
find_path(Imath_INCLUDE_DIR Imath/half.h)
find_path(fmt_INCLUDE_DIR fmt/format.h)
set(OpenImageIO_FOUND TRUE)
foreach(_file ${STRATA_OIIO_LIBRARIES} "${_oiio_headers}/OpenImageIO/oiioversion.h.in")
  if(NOT EXISTS "${_file}")
    set(OpenImageIO_FOUND FALSE)
  endif()
endforeach()
if(NOT OpenImageIO_FOUND)
  message(FATAL_ERROR "Strata needs OpenImageIO ${STRATA_OIIO_VERSION}'s wheel and source distribution in "
                      "${STRATA_OIIO_DIR}: run scripts/setup.sh, which fetches and unpacks them")
endif()
strata_require(Imath_INCLUDE_DIR "Imath" "libimath-dev")
strata_require(fmt_INCLUDE_DIR "fmt (OpenImageIO's headers use it, header-only)" "libfmt-dev")
# the two headers OpenImageIO's own build generates: oiioversion.h (its version and namespaces, as
# the wheel was built: header-only fmt, inner namespace v<major>_<minor>) and detail/fmt/ (the fmt
# headers it copies in)
set(_oiio_generated "${CMAKE_BINARY_DIR}/openimageio-include")
function(strata_oiio_version_header template output)  # a function: its PROJECT_* names stay local
  string(REPLACE "." ";" parts "${STRATA_OIIO_VERSION}")
  list(GET parts 0 PROJECT_VERSION_MAJOR)
  list(GET parts 1 PROJECT_VERSION_MINOR)
  list(GET parts 2 PROJECT_VERSION_PATCH)
  list(GET parts 3 PROJECT_VERSION_TWEAK)
  set(PROJECT_VERSION_RELEASE_TYPE "")
  set(OIIO_USE_COMPILED_FMT_VALUE 0)
  set(PROJ_NAMESPACE OpenImageIO)
  set(PROJ_VERSION_NAMESPACE "v${PROJECT_VERSION_MAJOR}_${PROJECT_VERSION_MINOR}")
  file(STRINGS "${Imath_INCLUDE_DIR}/Imath/ImathConfig.h" imath REGEX "define IMATH_VERSION_(MAJOR|MINOR) ")
  string(REGEX REPLACE ".*IMATH_VERSION_MAJOR ([0-9]+).*" "\\1" Imath_VERSION_MAJOR "${imath}")
  string(REGEX REPLACE ".*IMATH_VERSION_MINOR ([0-9]+).*" "\\1" Imath_VERSION_MINOR "${imath}")
  configure_file("${template}" "${output}" @ONLY)
endfunction()
strata_oiio_version_header("${_oiio_headers}/OpenImageIO/oiioversion.h.in" "${_oiio_generated}/OpenImageIO/oiioversion.h")
file(GLOB _fmt_headers "${fmt_INCLUDE_DIR}/fmt/*.h")
file(COPY ${_fmt_headers} DESTINATION "${_oiio_generated}/OpenImageIO/detail/fmt")
add_library(strata_oiio INTERFACE)
target_include_directories(strata_oiio SYSTEM INTERFACE "${_oiio_generated}" "${_oiio_headers}" "${Imath_INCLUDE_DIR}"
                                                        "${Imath_INCLUDE_DIR}/Imath")
target_link_libraries(strata_oiio INTERFACE ${STRATA_OIIO_LIBRARIES})
# GMP (CGAL's exact numbers) ships too, as Debian's libgmp.so.10 in lib/: its libgmp.a is not
# position-independent (memory.o's stderr relocation), so it cannot be linked into the module.
# MPFR is linked by CGAL's target but never called, so the module needs none.
find_library(STRATA_GMP_RUNTIME NAMES libgmp.so.10)
strata_require(STRATA_GMP_RUNTIME "GMP" "libgmp-dev")
list(APPEND STRATA_SHIPPED_LIBRARIES ${STRATA_OIIO_LIBRARIES} "${STRATA_GMP_RUNTIME}")
find_package(glm CONFIG QUIET)
strata_require(glm_FOUND "GLM" "libglm-dev")
find_package(CGAL CONFIG QUIET)
strata_require(CGAL_FOUND "CGAL (with GMP and MPFR)" "libcgal-dev libgmp-dev libmpfr-dev")
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(LIB3MF QUIET IMPORTED_TARGET lib3MF)
endif()
strata_require(LIB3MF_FOUND "lib3mf" "lib3mf-dev pkg-config")  # the tests read our 3MF back with it
find_package(ZLIB QUIET)
strata_require(ZLIB_FOUND "zlib" "zlib1g-dev")
find_package(nlohmann_json 3.10 CONFIG QUIET)  # header-only: report.json, relight's info.json
strata_require(nlohmann_json_FOUND "nlohmann-json (3.10+)" "nlohmann-json3-dev")

# --- the core: one static library, linked into the module, the tests and the benches
file(GLOB STRATA_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/native/src/*/*.cpp")
add_library(strata_core STATIC ${STRATA_CORE_SOURCES})
target_include_directories(strata_core PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/native/include"
                                       PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/native/src")
# The renderer's lighting loops are vectorised, which needs two promises that hold for the whole
# core: it never reads errno after maths (-fno-math-errno: sqrt becomes an instruction) and never
# enables floating-point traps (-fno-trapping-math: a division may run in a lane whose result
# is discarded). Neither changes a computed value.
# (clang-cl, the Windows recipe of docs/other-platforms.md, takes GCC-style options after /clang:)
if(CMAKE_CXX_COMPILER_FRONTEND_VARIANT STREQUAL "MSVC")
  set(STRATA_GNU_OPTION "/clang:")
else()
  set(STRATA_GNU_OPTION "")
endif()
target_compile_options(strata_core PRIVATE ${STRATA_WARNINGS} ${STRATA_GNU_OPTION}-fno-math-errno
                                           ${STRATA_GNU_OPTION}-fno-trapping-math)
# The module is loaded with dlopen, so its thread-local variables (CGAL's, a few of ours) would be
# allocated lazily, on a worker thread's first touch, and glibc aborts the process when that
# allocation fails ("cannot allocate memory for thread-local data"): out of memory would kill
# Blender. In the initial-exec model they live in the static TLS block that pthread_create
# allocates with the thread (136 bytes in all, well inside glibc's reserve for dlopen'ed
# modules), so a thread that cannot get them is refused at creation, which the worker pool
# tolerates (strata/workers.hpp).
target_compile_options(strata_core PUBLIC ${STRATA_GNU_OPTION}-ftls-model=initial-exec)
# Compile flags follow the subsystem folders. CGAL's target adds -frounding-math to everything
# that links it, which stops vectorisation; only CGAL's exact predicates need it (validate/, and
# the CGAL uses elsewhere), never the renderer, which runs in the default rounding mode and is
# float shading through and through: the whole render/ folder opts out.
file(GLOB STRATA_RENDER_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/native/src/render/*.cpp")
set_source_files_properties(${STRATA_RENDER_SOURCES} PROPERTIES COMPILE_OPTIONS ${STRATA_GNU_OPTION}-fno-rounding-math)
# Inside render/, the three passes that rasterize (the per-layer pass in SIMD lanes, the A-buffer
# and alpha blending with the scalar rasterizer, in any clone) must see bit-identical fragment
# depths, so they never contract a * b + c into one rounding. The shading keeps its contractions
# (FMA in the AVX2 / AVX-512 clones), which is why this is not the whole folder.
set_property(SOURCE native/src/render/layer_pass.cpp native/src/render/abuffer.cpp
                    native/src/render/alpha_blend.cpp
             APPEND PROPERTY COMPILE_OPTIONS ${STRATA_GNU_OPTION}-ffp-contract=off)
target_compile_definitions(strata_core PUBLIC STRATA_VERSION="${STRATA_VERSION}"
                                              GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
target_link_libraries(strata_core PUBLIC glm::glm strata_oiio CGAL::CGAL
                                         ZLIB::ZLIB Threads::Threads nlohmann_json::nlohmann_json)

# --- the Python module: CPython limited API 3.11, one abi3 binary for every Blender with Python >= 3.11
file(GLOB STRATA_BINDING_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/native/python/*.cpp")
add_library(_strata MODULE ${STRATA_BINDING_SOURCES})
target_include_directories(_strata PRIVATE ${Python3_INCLUDE_DIRS})
target_compile_definitions(_strata PRIVATE Py_LIMITED_API=0x030B0000)
target_compile_options(_strata PRIVATE ${STRATA_WARNINGS})
target_link_libraries(_strata PRIVATE strata_core)
# the interpreter provides the Python symbols; our own dependencies are linked in
set_target_properties(_strata PROPERTIES PREFIX "" OUTPUT_NAME "_strata" SUFFIX ".abi3.so")
# (the link options below are GNU ld's and Linux's; docs/other-platforms.md gives macOS's and
# Windows' equivalents, untested here)
target_link_options(_strata PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined
                                    -Wl,--unresolved-symbols=ignore-in-object-files)
# the libraries it ships beside itself (OpenImageIO's, in lib/ of the staged add-on) are found
# through its own folder, never through an absolute path of the build machine
# (the RPATH properties, not a -Wl,-rpath option: CMake escapes $ORIGIN in those itself, where a
# link option's "$" came out doubly escaped, as "$/lib", in the sanitizer build)
set_target_properties(_strata PROPERTIES BUILD_WITH_INSTALL_RPATH TRUE INSTALL_RPATH "$ORIGIN/lib")
target_link_options(_strata PRIVATE -Wl,--enable-new-dtags
                                    "-Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/native/compat/module.map")
set_property(TARGET _strata APPEND PROPERTY LINK_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/native/compat/module.map")
# its glibc floor is Blender's, 2.28: the references the build machine's newer glibc binds above
# it go through native/compat/glibc_floor.c to the old versions (the sanitizer build keeps the
# newest: the ASan runtime intercepts some of them)
set(STRATA_GLIBC_WRAPPED hypot log pow stat pthread_cond_clockwait __libc_single_threaded)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux" AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND NOT STRATA_SANITIZE)
  target_sources(_strata PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/native/compat/glibc_floor.c")
  foreach(_symbol ${STRATA_GLIBC_WRAPPED})
    target_link_options(_strata PRIVATE "-Wl,--wrap=${_symbol}")
  endforeach()
endif()

# --- the staged add-on: build/strata/ and build/strata-<version>-linux_x64.zip, the zip made and
# validated by Blender's own extension tool, which every bpy module ships (setup.sh's .venv has one)
set(STRATA_STAGE_DIR "${CMAKE_BINARY_DIR}/strata")
set(STRATA_ZIP "${CMAKE_BINARY_DIR}/strata-${STRATA_VERSION}-linux_x64.zip")
if(NOT STRATA_BLENDER_EXT)
  file(GLOB _strata_blender_ext
       "${CMAKE_CURRENT_SOURCE_DIR}/.venv/lib/python3*/site-packages/bpy/*/scripts/addons_core/bl_pkg/cli/blender_ext.py")
  list(SORT _strata_blender_ext)
  list(POP_BACK _strata_blender_ext STRATA_BLENDER_EXT)
endif()
set(STRATA_BLENDER_EXT "${STRATA_BLENDER_EXT}" CACHE FILEPATH "Blender's extension tool, bl_pkg/cli/blender_ext.py")
if(NOT EXISTS "${STRATA_BLENDER_EXT}")
  message(FATAL_ERROR "Strata's zip is built by Blender's extension tool (bl_pkg/cli/blender_ext.py of the bpy "
                      "module): run scripts/setup.sh, which installs bpy into .venv, or pass -DSTRATA_BLENDER_EXT=")
endif()
file(GLOB_RECURSE STRATA_ADDON_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/addon/*.py")
file(GLOB STRATA_SHADER_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.glsl")
add_custom_command(
  OUTPUT "${STRATA_ZIP}"
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DSTAGE_DIR=${STRATA_STAGE_DIR}
          -DMODULE=$<TARGET_FILE:_strata> -DZIP=${STRATA_ZIP}
          -DPYTHON=${Python3_EXECUTABLE} -DBLENDER_EXT=${STRATA_BLENDER_EXT}
          "-DLIBRARIES=${STRATA_SHIPPED_LIBRARIES}" -DLIBRARY_NOTICES=${STRATA_OIIO_DIR}/wheel/openimageio-${STRATA_OIIO_VERSION}.dist-info/licenses
          -P "${CMAKE_CURRENT_SOURCE_DIR}/scripts/stage.cmake"
  DEPENDS _strata ${STRATA_ADDON_FILES} ${STRATA_SHADER_FILES} ${STRATA_SHIPPED_LIBRARIES}
          "${CMAKE_CURRENT_SOURCE_DIR}/blender_manifest.toml" "${CMAKE_CURRENT_SOURCE_DIR}/scripts/stage.cmake"
  COMMENT "Staging the add-on into ${STRATA_STAGE_DIR} and ${STRATA_ZIP}"
  VERBATIM)
add_custom_target(stage ALL DEPENDS "${STRATA_ZIP}")

# --- tests
if(STRATA_BUILD_TESTS)
  find_package(GTest CONFIG QUIET)
  strata_require(GTest_FOUND "GoogleTest" "libgtest-dev libgmock-dev")
  enable_testing()
  include(GoogleTest)
  file(GLOB STRATA_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/native/*.cpp")
  add_executable(strata_tests ${STRATA_TEST_SOURCES})
  target_include_directories(strata_tests PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/native/src")
  target_compile_options(strata_tests PRIVATE ${STRATA_WARNINGS})
  target_compile_definitions(strata_tests PRIVATE
                             STRATA_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tests/data")
  target_link_libraries(strata_tests PRIVATE strata_core PkgConfig::LIB3MF GTest::gtest_main GTest::gmock)
  gtest_discover_tests(strata_tests DISCOVERY_TIMEOUT 60)
endif()

# --- benchmarks (separate from the tests; results go to BENCHMARKS.md)
if(STRATA_BUILD_BENCH)
  find_package(benchmark CONFIG QUIET)
  strata_require(benchmark_FOUND "Google Benchmark" "libbenchmark-dev")
  # the render benchmark measures Embree's all-hits ray casting as its peer when Embree is there
  find_package(embree 3 CONFIG QUIET)
  file(GLOB STRATA_BENCH_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp")
  foreach(src ${STRATA_BENCH_SOURCES})
    get_filename_component(name "${src}" NAME_WE)
    add_executable(${name} "${src}")
    target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/native/src")
    target_link_libraries(${name} PRIVATE strata_core benchmark::benchmark)
    if(embree_FOUND)
      target_link_libraries(${name} PRIVATE embree)
      target_compile_definitions(${name} PRIVATE STRATA_HAVE_EMBREE=1)
    endif()
  endforeach()
endif()

# --- fuzzing (STRATA_BUILD_FUZZ): one libFuzzer target per native entry point, tests/fuzz/*.cpp.
# Needs clang (Debian: clang, libclang-rt-dev); see scripts/fuzz.sh and docs/hardening.md. The
# core is instrumented for coverage (fuzzer-no-link) and checked by ASan + UBSan.
option(STRATA_BUILD_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)
if(STRATA_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "STRATA_BUILD_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++ "
                        "-DCMAKE_C_COMPILER=clang (or run scripts/fuzz.sh)")
  endif()
  set(STRATA_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  target_compile_options(strata_core PRIVATE -fsanitize=fuzzer-no-link ${STRATA_FUZZ_FLAGS})
  file(GLOB STRATA_FUZZ_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/fuzz_*.cpp")
  add_custom_target(fuzz)
  foreach(src ${STRATA_FUZZ_SOURCES})
    get_filename_component(name "${src}" NAME_WE)
    add_executable(${name} "${src}")
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${STRATA_FUZZ_FLAGS} ${STRATA_WARNINGS})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE strata_core)
    add_dependencies(fuzz ${name})
  endforeach()
endif()
# --- end of fuzzing
