# rampart::sumo - the SUMO bridge (docs/sumo.md): export a scenario to SUMO, run it,
# convert its outputs, import any SUMO corridor. Only the program and tests/sumo link it.
# Depends on: rampart::model, rampart::io.
file(GLOB RAMPART_SUMO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(rampart_sumo ${RAMPART_SUMO_SOURCES})
add_library(rampart::sumo ALIAS rampart_sumo)
set_target_properties(rampart_sumo PROPERTIES EXPORT_NAME sumo OUTPUT_NAME rampart_sumo)
target_include_directories(rampart_sumo PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(rampart_sumo PUBLIC rampart_model rampart_io)
target_compile_options(rampart_sumo PRIVATE ${RAMPART_ARCH_FLAGS})
install(TARGETS rampart_sumo EXPORT rampartTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
