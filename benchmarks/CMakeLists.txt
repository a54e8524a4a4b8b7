# Benchmark programs (not tests): each prints ratios against a peer measured in the same run.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(src ${bench_sources})
  get_filename_component(stem ${src} NAME_WE)
  add_executable(${stem} ${src})
  target_link_libraries(${stem} PRIVATE rampart_model rampart_sdp ${RAMPART_DESIGN_TARGET}
    ${RAMPART_VERIFY_TARGET} fmt::fmt)
  target_compile_options(${stem} PRIVATE ${RAMPART_ARCH_FLAGS})
  target_compile_definitions(${stem} PRIVATE RAMPART_SDPLIB_DIR="${RAMPART_SDPLIB_DIR}")
endforeach()
# The start-up and SDPLIB benchmarks run the program itself (whole-process timings).
foreach(bench startup_bench sdplib_bench)
  target_compile_definitions(${bench} PRIVATE RAMPART_CLI_PATH="$<TARGET_FILE:rampart>")
  add_dependencies(${bench} rampart)
endforeach()
