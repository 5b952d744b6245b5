cmake_minimum_required(VERSION 3.25)
project(vigil VERSION 0.1.0 LANGUAGES CXX)

# vigil: a simulation service for heterogeneous multi-robot patrol and
# emitter search. Layout mirrors the architecture (see README and
# docs/ARCHITECTURE.md): core/ is the simulation library and depends on no
# other part; catalog/ reads map files for it; report/ renders what people
# read of it; client/ is the `vigil` command line.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VIGIL_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(VIGIL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(VIGIL_BUILD_BENCH "Build the Google Benchmark programs in bench/" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

add_compile_options(-Wall -Wextra)
if(VIGIL_WERROR)
  add_compile_options(-Werror)
endif()

# VIGIL_SANITIZE=address (ASan+UBSan) or thread (TSan): everything but the
# generated gRPC code instrumented, in its own build folder (build-asan/,
# build-tsan/; docs/DEVELOPERS.md). Not with VIGIL_FUZZ.
# (The container image's build context has no tests/: nothing to sanitize.)
if(EXISTS "${CMAKE_SOURCE_DIR}/tests/sanitizers/sanitizers.cmake")
  include(tests/sanitizers/sanitizers.cmake)
else()
  macro(vigil_sanitize_flags)
  endmacro()
  macro(vigil_sanitize_executables)
  endmacro()
endif()

# VIGIL_FUZZ=ON (with clang): only the libFuzzer targets in fuzz/ and the
# parsers they reach, instrumented with ASan and UBSan; no gRPC, no tests.
# A separate build folder: fuzz/run.sh and deploy/test.sh use build-fuzz/.
option(VIGIL_FUZZ "Build only the libFuzzer targets in fuzz/ (needs clang)" OFF)
if(VIGIL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VIGIL_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
  find_package(nlohmann_json 3 REQUIRED CONFIG)
  find_package(yaml-cpp REQUIRED CONFIG)
  find_package(Threads REQUIRED)
  set(VIGIL_BUILD_TESTS OFF)
  set(VIGIL_BUILTIN_MAPS_DIR "${CMAKE_SOURCE_DIR}/maps" CACHE PATH "Folder of the maps shipped with vigil")
  add_subdirectory(core)
  add_subdirectory(fuzz)
  return()
endif()

vigil_sanitize_flags()

# Every library comes from a Debian 12 package, found through its CMake
# package or pkg-config (docs/DEPENDENCIES.md says why each is here).
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(yaml-cpp REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(PNG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(spdlog REQUIRED)
# cpp-httplib is the tests' and benches' HTTP client; none of the three
# programs links it (vigild's REST server is its own, over Boost.Beast).
if(VIGIL_BUILD_TESTS OR VIGIL_BUILD_BENCH)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
endif()

# Where the project's own maps live, the last folder on every map path.
set(VIGIL_BUILTIN_MAPS_DIR "${CMAKE_SOURCE_DIR}/maps" CACHE PATH
    "Folder of the maps shipped with vigil (last on the map search path)")

if(VIGIL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED CONFIG)
  include(GoogleTest)
  # Tests read patrolling_sim's maps from ../shared, never from a copy.
  set(VIGIL_SHARED_MAPS_DIR "${CMAKE_SOURCE_DIR}/../shared/maps/patrolling_sim" CACHE PATH
      "patrolling_sim's maps, read by the tests")
endif()

add_subdirectory(core)
add_subdirectory(report)
add_subdirectory(catalog)
add_subdirectory(proto)
add_subdirectory(db)
add_subdirectory(client)
add_subdirectory(worker)
add_subdirectory(server)

if(VIGIL_BUILD_TESTS)
  add_subdirectory(tests)
endif()

if(VIGIL_BUILD_BENCH)
  find_package(benchmark REQUIRED CONFIG)
  add_subdirectory(bench)
endif()

vigil_sanitize_executables()

# `cmake --install build --prefix DIR`: the three programs in bin/, the page
# in share/vigil/web (where vigild finds it by default).
include(GNUInstallDirs)
install(TARGETS vigild vigil-worker vigil RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY web/ DESTINATION ${CMAKE_INSTALL_DATADIR}/vigil/web)
