# rampart::verify - Lipschitz checks, randomized L-infinity runs, UKF baseline.
# Depends on: rampart::model, rampart::design (gain files), NLopt, Threads.
file(GLOB RAMPART_VERIFY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
if(RAMPART_VERIFY_SOURCES)
  add_library(rampart_verify ${RAMPART_VERIFY_SOURCES})
  add_library(rampart::verify ALIAS rampart_verify)
  set_target_properties(rampart_verify PROPERTIES EXPORT_NAME verify OUTPUT_NAME rampart_verify)
  target_include_directories(rampart_verify PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(rampart_verify PUBLIC rampart_model ${RAMPART_DESIGN_TARGET} NLopt::nlopt_cxx Threads::Threads)
  target_compile_options(rampart_verify PRIVATE ${RAMPART_ARCH_FLAGS})
  install(TARGETS rampart_verify EXPORT rampartTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  set(RAMPART_VERIFY_TARGET rampart_verify PARENT_SCOPE)
endif()
