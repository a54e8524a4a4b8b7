# The `rampart` program: one executable, one file per subcommand (cmd_*.cc).
file(GLOB RAMPART_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(rampart ${RAMPART_CLI_SOURCES})
target_link_libraries(rampart PRIVATE rampart_model rampart_sdp ${RAMPART_DESIGN_TARGET}
  ${RAMPART_VERIFY_TARGET} CLI11::CLI11 fmt::fmt)
target_compile_options(rampart PRIVATE ${RAMPART_ARCH_FLAGS})
install(TARGETS rampart EXPORT rampartTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# MPI for the sweep runner (docs/sweeps.md): optional. AUTO uses it when found
# (Debian openmpi-bin, libopenmpi-dev); without it `rampart sweep` runs on threads.
set(RAMPART_WITH_MPI AUTO CACHE STRING "Build the MPI engine of rampart sweep: AUTO, ON or OFF")
set_property(CACHE RAMPART_WITH_MPI PROPERTY STRINGS AUTO ON OFF)
if(NOT RAMPART_WITH_MPI STREQUAL "OFF")
  if(RAMPART_WITH_MPI STREQUAL "ON")
    find_package(MPI REQUIRED COMPONENTS CXX)
  else()
    find_package(MPI QUIET COMPONENTS CXX)
  endif()
  if(MPI_CXX_FOUND)
    target_link_libraries(rampart PRIVATE MPI::MPI_CXX)
    target_compile_definitions(rampart PRIVATE RAMPART_HAVE_MPI)
    message(STATUS "rampart sweep: MPI engine on (${MPI_CXX_LIBRARY_VERSION_STRING})")
  else()
    message(STATUS "rampart sweep: MPI not found, threads only")
  endif()
endif()
