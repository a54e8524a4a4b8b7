# libFuzzer harnesses (docs/reliability.md, "Fuzzing"), built with RAMPART_FUZZ=ON (clang,
# ASan + UBSan). Each harness X_fuzz.cc gives the program rampart_X_fuzz and the CTest entry
# fuzz.X (label `fuzz`), which runs it for RAMPART_FUZZ_SECONDS (or RAMPART_FUZZ_RUNS
# executions) from the seeds in corpus/X
# (read only; new inputs go to the build folder). tools/fuzz.sh runs them longer.
#
# A finding stops the run with a non-zero exit: a crash, a sanitizer report, an exception
# other than the reader's bad-input one (std::bad_alloc included), one input taking more
# than 10 s, or more than 2 GiB (RSS, or one allocation).
set(RAMPART_FUZZ_SECONDS 5 CACHE STRING "Seconds per harness in the fuzz.* CTest entries")
set(RAMPART_FUZZ_RUNS -1 CACHE STRING "Most executions per harness in the fuzz.* CTest entries (-1: no limit)")
math(EXPR rampart_fuzz_timeout "${RAMPART_FUZZ_SECONDS} + 300")
set(RAMPART_FUZZ_FLAGS -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 -max_len=65536
    -print_final_stats=1)

# The libraries each harness reads through (only these are built for it), and the sources of
# a bigger library compiled into the harness instead of the whole library
# (rampart_fuzz_sources_X): the region reader is design's, the measurement readers are
# verify's, but they use only rampart::model, so the sanitizer build needs neither library.
set(rampart_fuzz_libs_scenario rampart_model)
set(rampart_fuzz_libs_region rampart_model)
set(rampart_fuzz_sources_region ${PROJECT_SOURCE_DIR}/design/src/region_file.cc)
set(rampart_fuzz_libs_gain_file rampart_model)
set(rampart_fuzz_libs_sdpa rampart_sdp)
set(rampart_fuzz_libs_csv rampart_model)
set(rampart_fuzz_libs_sumo rampart_sumo)
set(rampart_fuzz_libs_measurement rampart_model)
set(rampart_fuzz_sources_measurement ${PROJECT_SOURCE_DIR}/verify/src/measurement_csv.cc)

# Coverage feedback (-fsanitize=fuzzer-no-link) for the libraries the harnesses read through
# and the rampart libraries those link, and for nothing else: the unit tests and the
# libraries no harness links (design, verify, sweep) need only ASan + UBSan, and the
# coverage callbacks on every edge and comparison cost compile and run time there
# (docs/reliability.md, "Sanitizer build in CI").
# rampart_fuzz_instrument(LIBS...): those LIBS and every rampart_* library they link.
function(rampart_fuzz_instrument)
  set(rampart_fuzz_instrumented)
  set(rampart_fuzz_pending ${ARGN})
  while(rampart_fuzz_pending)
    list(POP_FRONT rampart_fuzz_pending lib)
    if(lib IN_LIST rampart_fuzz_instrumented OR NOT lib MATCHES "^rampart_" OR NOT TARGET ${lib})
      continue()
    endif()
    list(APPEND rampart_fuzz_instrumented ${lib})
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
    get_target_property(deps ${lib} LINK_LIBRARIES)
    if(deps)
      list(APPEND rampart_fuzz_pending ${deps})
    endif()
  endwhile()
  message(STATUS "rampart fuzz: coverage-instrumented libraries: ${rampart_fuzz_instrumented}")
endfunction()

file(GLOB harnesses CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cc)
foreach(src ${harnesses})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" name ${stem})
  if(NOT DEFINED rampart_fuzz_libs_${name})
    message(FATAL_ERROR "tests/fuzz: name the libraries of ${stem}.cc in rampart_fuzz_libs_${name}")
  endif()
  set(exe rampart_${stem})
  add_executable(${exe} ${src} ${rampart_fuzz_sources_${name}})
  target_link_libraries(${exe} PRIVATE ${rampart_fuzz_libs_${name}})
  list(APPEND rampart_fuzz_read ${rampart_fuzz_libs_${name}})
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${exe} PRIVATE -fsanitize=fuzzer ${RAMPART_ARCH_FLAGS})
  target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  set(work ${CMAKE_CURRENT_BINARY_DIR}/${name})
  file(MAKE_DIRECTORY ${work}/corpus)
  add_test(NAME fuzz.${name}
    COMMAND $<TARGET_FILE:${exe}> -max_total_time=${RAMPART_FUZZ_SECONDS} -runs=${RAMPART_FUZZ_RUNS}
            ${RAMPART_FUZZ_FLAGS}
            -artifact_prefix=${work}/ ${work}/corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT ${rampart_fuzz_timeout}
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1")
endforeach()
rampart_fuzz_instrument(${rampart_fuzz_read})
