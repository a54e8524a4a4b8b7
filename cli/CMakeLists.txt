# The `rampart` program: one executable, one file per subcommand (cmd_*.cc).
file(GLOB RAMPART_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(rampart ${RAMPART_CLI_SOURCES})
target_link_libraries(rampart PRIVATE rampart_model rampart_sdp ${RAMPART_DESIGN_TARGET}
  ${RAMPART_VERIFY_TARGET} rampart_sweep rampart_sumo CLI11::CLI11 fmt::fmt)
target_compile_options(rampart PRIVATE ${RAMPART_ARCH_FLAGS})
install(TARGETS rampart EXPORT rampartTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# MPI for the sweep runner (docs/sweeps.md): optional. AUTO uses it when found
# (Debian openmpi-bin, libopenmpi-dev); without it `rampart sweep` runs on threads.
# The MPI engine is a plugin, librampart_mpi.so beside the program (sweep/mpi/), opened
# only under mpirun/srun: the program itself does not link libmpi, so every other run
# starts without MPI's libraries (docs/decisions.md, "MPI loaded on demand").
set(RAMPART_WITH_MPI AUTO CACHE STRING "Build the MPI engine of rampart sweep: AUTO, ON or OFF")
set_property(CACHE RAMPART_WITH_MPI PROPERTY STRINGS AUTO ON OFF)
if(NOT RAMPART_WITH_MPI STREQUAL "OFF")
  if(RAMPART_WITH_MPI STREQUAL "ON")
    find_package(MPI REQUIRED COMPONENTS CXX)
  else()
    find_package(MPI QUIET COMPONENTS CXX)
  endif()
  if(MPI_CXX_FOUND)
    add_library(rampart_mpi MODULE ${PROJECT_SOURCE_DIR}/sweep/mpi/mpi_transport.cc)
    target_include_directories(rampart_mpi PRIVATE ${PROJECT_SOURCE_DIR}/include)
    target_link_libraries(rampart_mpi PRIVATE MPI::MPI_CXX)
    set_target_properties(rampart_mpi PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    add_dependencies(rampart rampart_mpi)
    install(TARGETS rampart_mpi LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/rampart)
    message(STATUS "rampart sweep: MPI engine on (${MPI_CXX_LIBRARY_VERSION_STRING}), plugin librampart_mpi.so")
  else()
    message(STATUS "rampart sweep: MPI not found, threads only")
  endif()
endif()
