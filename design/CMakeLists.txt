# rampart::sdp - our primal-dual interior-point SDP solver (design/sdp/).
# Depends on: rampart::io, Eigen, CHOLMOD, fmt.
# CHOLMOD loaded on first use (design/cholmod/, docs/decisions.md "CHOLMOD loaded on
# first use"): sdp and design link these forwarders instead of libcholmod, so the
# program starts without CHOLMOD's libraries (LAPACK, BLAS, METIS, gfortran, OpenMP).
get_filename_component(_cholmod_file "${CHOLMOD_LIBRARY}" REALPATH)
get_filename_component(_cholmod_file "${_cholmod_file}" NAME)
string(REGEX MATCH "^lib[^.]+\\.so\\.[0-9]+" RAMPART_CHOLMOD_SONAME "${_cholmod_file}")
if(NOT RAMPART_CHOLMOD_SONAME)
  set(RAMPART_CHOLMOD_SONAME "${_cholmod_file}")
endif()
add_library(rampart_cholmod STATIC ${CMAKE_CURRENT_SOURCE_DIR}/cholmod/cholmod_on_demand.cc)
set_target_properties(rampart_cholmod PROPERTIES EXPORT_NAME cholmod_on_demand)
target_include_directories(rampart_cholmod PUBLIC $<BUILD_INTERFACE:${CHOLMOD_INCLUDE_DIR}>)
target_compile_definitions(rampart_cholmod PRIVATE RAMPART_CHOLMOD_SONAME="${RAMPART_CHOLMOD_SONAME}")
target_link_libraries(rampart_cholmod PRIVATE ${CMAKE_DL_LIBS})

file(GLOB RAMPART_SDP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sdp/*.cc)
rampart_library(sdp ${RAMPART_SDP_SOURCES} NO_INSTALL)
target_link_libraries(rampart_sdp PUBLIC rampart_io Eigen3::Eigen fmt::fmt PRIVATE rampart_cholmod)

# rampart::design - LMI layer, Theorem 1 formulations, NLopt search, gain files (design/src/).
# Depends on: rampart::model, rampart::sdp, NLopt.
file(GLOB RAMPART_DESIGN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
if(RAMPART_DESIGN_SOURCES)
  rampart_library(design ${RAMPART_DESIGN_SOURCES} NO_INSTALL)
  target_link_libraries(rampart_design PUBLIC rampart_model rampart_sdp NLopt::nlopt_cxx PRIVATE rampart_cholmod)
  set(RAMPART_DESIGN_TARGET rampart_design)
  set(RAMPART_DESIGN_TARGET rampart_design PARENT_SCOPE)
endif()
install(TARGETS rampart_cholmod rampart_sdp ${RAMPART_DESIGN_TARGET} EXPORT rampartTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
