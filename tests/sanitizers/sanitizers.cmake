# VIGIL_SANITIZE=address|thread: the whole service and its tests built with
# AddressSanitizer + UBSan, or with ThreadSanitizer, in a build folder of
# their own (deploy/test.sh uses build-asan/ and build-tsan/; see
# docs/DEVELOPERS.md). Included by the top CMakeLists.txt twice:
# vigil_sanitize_flags() before the targets, vigil_sanitize_executables()
# after them.
#
# Why the generated gRPC code is left uninstrumented: it is the slowest part
# of a build, it is not ours, and Debian's gRPC and Protobuf libraries it
# calls are uninstrumented anyway. Compiled with exactly the main build's
# flags, its objects come out of ccache from the main build even on a cold
# CI run (the main build compiles them a minute before).

set(VIGIL_SANITIZE "" CACHE STRING "Instrument everything: address (ASan+UBSan) or thread (TSan)")
set_property(CACHE VIGIL_SANITIZE PROPERTY STRINGS "" address thread)

macro(vigil_sanitize_flags)
  # The options every target has before the sanitizer's (-Wall -Wextra
  # [-Werror]); proto/CMakeLists.txt gives vigil_proto exactly these.
  get_directory_property(VIGIL_PLAIN_COMPILE_OPTIONS COMPILE_OPTIONS)
  if(VIGIL_SANITIZE STREQUAL "address")
    set(VIGIL_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined)
  elseif(VIGIL_SANITIZE STREQUAL "thread")
    set(VIGIL_SANITIZER_FLAGS -fsanitize=thread)
    # Headers must see the libraries as they were built, uninstrumented:
    # protobuf's MapFieldBase has two more members when __SANITIZE_THREAD__
    # is defined (map_field.h), so our inline code and Debian's
    # libprotobuf disagreed on its layout and ClaimTrials crashed in
    # Map::count (absl's and gRPC's headers switch on it too). VIGIL_TSAN
    # tells sanitizer_defaults.cc which options to compile in.
    set(VIGIL_SANITIZER_COMPILE_ONLY -U__SANITIZE_THREAD__ -DVIGIL_TSAN=1)
  elseif(NOT VIGIL_SANITIZE STREQUAL "")
    message(FATAL_ERROR "VIGIL_SANITIZE is '${VIGIL_SANITIZE}': use address, thread or nothing")
  endif()
  if(VIGIL_SANITIZE)
    # -O1 -g1: fast enough for the process tests, and reports with lines
    # (-g1 is line tables and function names: what a report needs, at a
    # fraction of -g's compile time on the cold CI build).
    # They follow the build type's -O3, so they win.
    add_compile_options(${VIGIL_SANITIZER_FLAGS} ${VIGIL_SANITIZER_COMPILE_ONLY} -fno-omit-frame-pointer -O1 -g1)
    add_link_options(${VIGIL_SANITIZER_FLAGS})
    # Reports go to files here (one per process: PREFIX.PID), so that a
    # report of a vigild or vigil-worker that a test started is kept even
    # when the test passes; deploy/test.sh prints them and fails.
    set(VIGIL_SANITIZER_LOG_DIR "${CMAKE_BINARY_DIR}/sanitizer-logs")
    file(MAKE_DIRECTORY "${VIGIL_SANITIZER_LOG_DIR}")
    set(VIGIL_SANITIZER_SUPP_DIR "${CMAKE_SOURCE_DIR}/tests/sanitizers")
    configure_file(${CMAKE_SOURCE_DIR}/tests/sanitizers/sanitizer_defaults.cc.in
                   ${CMAKE_BINARY_DIR}/sanitizer_defaults.cc @ONLY)
  endif()
endmacro()

# Every executable target under `dir`, into `out`.
function(vigil_executables_under dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  set(found)
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "EXECUTABLE")
      list(APPEND found ${t})
    endif()
  endforeach()
  foreach(d IN LISTS subdirs)
    vigil_executables_under(${d} sub)
    list(APPEND found ${sub})
  endforeach()
  set(${out} ${found} PARENT_SCOPE)
endfunction()

# Compiles the sanitizers' default options (sanitizer_defaults.cc.in) into
# every program, so that vigild and vigil-worker started by a test, or by
# hand, behave the same as the test itself; *SAN_OPTIONS still override.
macro(vigil_sanitize_executables)
  if(VIGIL_SANITIZE)
    vigil_executables_under(${CMAKE_SOURCE_DIR} vigil_all_executables)
    foreach(t IN LISTS vigil_all_executables)
      target_sources(${t} PRIVATE ${CMAKE_BINARY_DIR}/sanitizer_defaults.cc)
    endforeach()
  endif()
endmacro()
