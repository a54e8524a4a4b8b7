# rampart::sweep - the sweep runner (docs/sweeps.md): specs, items (certify, design,
# verify shards), the results file, the thread engine and the loader of the MPI engine
# (sweep/mpi/, a plugin built by cli/CMakeLists.txt when MPI is found).
# Depends on: rampart::design, rampart::verify, libdl.
file(GLOB RAMPART_SWEEP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
rampart_library(sweep ${RAMPART_SWEEP_SOURCES})
target_link_libraries(rampart_sweep PUBLIC rampart_verify rampart_design PRIVATE ${CMAKE_DL_LIBS})
# An installed program finds the MPI plugin here, relative to its own folder.
file(RELATIVE_PATH RAMPART_PLUGIN_DIR_FROM_BIN ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}
     ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/rampart)
target_compile_definitions(rampart_sweep PRIVATE RAMPART_PLUGIN_DIR_FROM_BIN="${RAMPART_PLUGIN_DIR_FROM_BIN}")
