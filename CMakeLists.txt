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
# the renderer's 8-lane vector helpers (native/src/render/lanes.hpp) are inline only: GCC's notes that
# passing 32-byte vectors without AVX would change the calling convention concern no real call
# (and GCC emits some of them where a #pragma cannot silence them)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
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
# Debian's OpenImageIOConfig.cmake points at OpenCV and PyImath files that the -dev packages do
# not pull in, so the library is located directly (headers + the two shared libraries)
find_path(OpenImageIO_INCLUDE_DIR OpenImageIO/imageio.h)
find_library(OpenImageIO_LIBRARY OpenImageIO)
find_library(OpenImageIO_Util_LIBRARY OpenImageIO_Util)
find_path(Imath_INCLUDE_DIR Imath/half.h)
if(OpenImageIO_INCLUDE_DIR AND OpenImageIO_LIBRARY AND OpenImageIO_Util_LIBRARY AND Imath_INCLUDE_DIR)
  set(OpenImageIO_FOUND TRUE)
endif()
strata_require(OpenImageIO_FOUND "OpenImageIO" "libopenimageio-dev")
add_library(strata_oiio INTERFACE)
target_include_directories(strata_oiio INTERFACE "${OpenImageIO_INCLUDE_DIR}" "${Imath_INCLUDE_DIR}"
                                                 "${Imath_INCLUDE_DIR}/Imath")
target_link_libraries(strata_oiio INTERFACE "${OpenImageIO_LIBRARY}" "${OpenImageIO_Util_LIBRARY}")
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
target_compile_options(strata_core PRIVATE ${STRATA_WARNINGS} -fno-math-errno -fno-trapping-math)
# The module is loaded with dlopen, so its thread-local variables (CGAL's, a few of ours) would be
# allocated lazily, on a worker thread's first touch, and glibc aborts the process when that
# allocation fails ("cannot allocate memory for thread-local data"): out of memory would kill
# Blender. In the initial-exec model they live in the static TLS block that pthread_create
# allocates with the thread (136 bytes in all, well inside glibc's reserve for dlopen'ed
# modules), so a thread that cannot get them is refused at creation, which the worker pool
# tolerates (strata/workers.hpp).
target_compile_options(strata_core PUBLIC -ftls-model=initial-exec)
# Compile flags follow the subsystem folders. CGAL's target adds -frounding-math to everything
# that links it, which stops vectorisation; only CGAL's exact predicates need it (validate/, and
# the CGAL uses elsewhere), never the renderer, which runs in the default rounding mode and is
# float shading through and through: the whole render/ folder opts out.
file(GLOB STRATA_RENDER_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/native/src/render/*.cpp")
set_source_files_properties(${STRATA_RENDER_SOURCES} PROPERTIES COMPILE_OPTIONS -fno-rounding-math)
# Inside render/, the three passes that rasterize (the per-layer pass in SIMD lanes, the A-buffer
# and alpha blending with the scalar rasterizer, in any clone) must see bit-identical fragment
# depths, so they never contract a * b + c into one rounding. The shading keeps its contractions
# (FMA in the AVX2 / AVX-512 clones), which is why this is not the whole folder.
set_property(SOURCE native/src/render/layer_pass.cpp native/src/render/abuffer.cpp
                    native/src/render/alpha_blend.cpp
             APPEND PROPERTY COMPILE_OPTIONS -ffp-contract=off)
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
target_link_options(_strata PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined
                                    -Wl,--unresolved-symbols=ignore-in-object-files)

# --- the staged add-on: build/strata/ and build/strata-<version>.zip
set(STRATA_STAGE_DIR "${CMAKE_BINARY_DIR}/strata")
set(STRATA_ZIP "${CMAKE_BINARY_DIR}/strata-${STRATA_VERSION}.zip")
file(GLOB_RECURSE STRATA_ADDON_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/addon/*.py")
file(GLOB STRATA_SHADER_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.glsl")
add_custom_command(
  OUTPUT "${STRATA_ZIP}"
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DSTAGE_DIR=${STRATA_STAGE_DIR}
          -DMODULE=$<TARGET_FILE:_strata> -DZIP=${STRATA_ZIP}
          -P "${CMAKE_CURRENT_SOURCE_DIR}/scripts/stage.cmake"
  DEPENDS _strata ${STRATA_ADDON_FILES} ${STRATA_SHADER_FILES}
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
