# libFuzzer harnesses (docs/reliability.md, "Fuzzing"), built with RAMPART_FUZZ=ON
# (clang, ASan + UBSan). Each harness X_fuzz.cc gives the program rampart_X_fuzz and the
# CTest entry fuzz.X, which runs it for RAMPART_FUZZ_SECONDS from the seeds in corpus/X
# (read only; new inputs go to the build folder). tools/fuzz.sh runs them longer.
set(RAMPART_FUZZ_SECONDS 20 CACHE STRING "Seconds per harness in the fuzz.* CTest entries")
set(RAMPART_FUZZ_FLAGS -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 -max_len=65536)

file(GLOB harnesses CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cc)
foreach(src ${harnesses})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" name ${stem})
  set(exe rampart_${stem})
  add_executable(${exe} ${src})
  target_link_libraries(${exe} PRIVATE rampart_model rampart_sdp ${RAMPART_DESIGN_TARGET} ${RAMPART_VERIFY_TARGET})
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  set(work ${CMAKE_CURRENT_BINARY_DIR}/${name})
  add_test(NAME fuzz.${name}
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1
            $<TARGET_FILE:${exe}> -max_total_time=${RAMPART_FUZZ_SECONDS} ${RAMPART_FUZZ_FLAGS}
            -artifact_prefix=${work}/ ${work}/corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 600)
  file(MAKE_DIRECTORY ${work}/corpus)
endforeach()
