# Test suite: Boost.Test through CTest. One executable per module folder; every
# *_test.cc file is one Boost.Test suite named after the file and one CTest entry.
set(RAMPART_TEST_ENV
  "RAMPART_SDPLIB_DIR=${RAMPART_SDPLIB_DIR}"
  "RAMPART_CLI=$<TARGET_FILE:rampart>"
  "RAMPART_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# Test cases labelled `heavy` (*boost::unit_test::label("heavy")) repeat, at a larger
# size or count, code paths that lighter cases of the same file already run. A build
# configured with -DRAMPART_TEST_EXCLUDE_LABEL=heavy leaves them out of every CTest
# entry; the sanitizer stage does so (docs/reliability.md, "Sanitizer build in CI").
set(RAMPART_TEST_EXCLUDE_LABEL "" CACHE STRING
  "Boost.Test label whose cases CTest does not run (empty: run every case)")
set(RAMPART_TEST_FILTER)
if(RAMPART_TEST_EXCLUDE_LABEL)
  set(RAMPART_TEST_FILTER "--run_test=!@${RAMPART_TEST_EXCLUDE_LABEL}")
endif()

function(rampart_add_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cc)
  if(NOT sources)
    return()
  endif()
  set(exe rampart_${folder}_tests)
  add_executable(${exe} ${CMAKE_CURRENT_SOURCE_DIR}/test_main.cc ${sources})
  target_link_libraries(${exe} PRIVATE ${ARGN} Boost::unit_test_framework)
  target_compile_definitions(${exe} PRIVATE BOOST_TEST_DYN_LINK)
  # Cases set options with designated initializers ({.runs = 40, .seed = 11}); the members
  # they leave out keep their defaults, which GCC's -Wextra reports for members without a
  # default member initializer (vectors, nested structs). Intended here.
  target_compile_options(${exe} PRIVATE -Wno-missing-field-initializers)
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  foreach(src ${sources})
    get_filename_component(stem ${src} NAME_WE)
    add_test(NAME ${folder}.${stem} COMMAND ${exe} --run_test=${stem} ${RAMPART_TEST_FILTER}
             --log_level=test_suite)
    set_tests_properties(${folder}.${stem} PROPERTIES ENVIRONMENT "${RAMPART_TEST_ENV}")
    # A test file that reads RAMPART_CLI, itself or through cli/cli_sandbox.h, runs the
    # rampart program (end to end): CTest label `end_to_end`. The sanitizer stage builds no
    # program and leaves these entries out (ctest -LE end_to_end, tools/sanitize.sh).
    file(READ ${src} text)
    if(text MATCHES "RAMPART_CLI|cli_sandbox\\.h")
      set_tests_properties(${folder}.${stem} PROPERTIES LABELS end_to_end)
    endif()
  endforeach()
endfunction()

rampart_add_test_folder(io rampart_io)
rampart_add_test_folder(model rampart_model)
rampart_add_test_folder(sumo rampart_sumo)
rampart_add_test_folder(sdp rampart_sdp rampart_model)
rampart_add_test_folder(cli rampart_model)
if(RAMPART_DESIGN_TARGET)
  rampart_add_test_folder(design rampart_design)
endif()
if(RAMPART_VERIFY_TARGET)
  rampart_add_test_folder(verify rampart_verify ${RAMPART_DESIGN_TARGET})
endif()
if(RAMPART_FUZZ)
  add_subdirectory(fuzz)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/install/CMakeLists.txt)
  add_subdirectory(install)
endif()
# The MPI sweep test reports "skipped" in CTest when mpirun is not installed.
if(TEST cli.sweep_mpi_test)
  set_tests_properties(cli.sweep_mpi_test PROPERTIES SKIP_REGULAR_EXPRESSION "mpirun is not installed")
endif()
