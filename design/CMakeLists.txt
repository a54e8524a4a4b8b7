# rampart::sdp - our primal-dual interior-point SDP solver (design/sdp/).
# Depends on: Eigen, CHOLMOD, fmt.
file(GLOB RAMPART_SDP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sdp/*.cc)
add_library(rampart_sdp ${RAMPART_SDP_SOURCES})
add_library(rampart::sdp ALIAS rampart_sdp)
set_target_properties(rampart_sdp PROPERTIES EXPORT_NAME sdp OUTPUT_NAME rampart_sdp)
target_include_directories(rampart_sdp PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(rampart_sdp PUBLIC Eigen3::Eigen fmt::fmt PRIVATE CHOLMOD::CHOLMOD)
target_compile_options(rampart_sdp PRIVATE ${RAMPART_ARCH_FLAGS})

# rampart::design - LMI layer, Theorem 1 formulations, NLopt search, gain files (design/src/).
# Depends on: rampart::model, rampart::sdp, NLopt.
file(GLOB RAMPART_DESIGN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
if(RAMPART_DESIGN_SOURCES)
  add_library(rampart_design ${RAMPART_DESIGN_SOURCES})
  add_library(rampart::design ALIAS rampart_design)
  set_target_properties(rampart_design PROPERTIES EXPORT_NAME design OUTPUT_NAME rampart_design)
  target_include_directories(rampart_design PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(rampart_design PUBLIC rampart_model rampart_sdp NLopt::nlopt_cxx PRIVATE CHOLMOD::CHOLMOD)
  target_compile_options(rampart_design PRIVATE ${RAMPART_ARCH_FLAGS})
  set(RAMPART_DESIGN_TARGET rampart_design)
  set(RAMPART_DESIGN_TARGET rampart_design PARENT_SCOPE)
endif()
install(TARGETS rampart_sdp ${RAMPART_DESIGN_TARGET} EXPORT rampartTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
