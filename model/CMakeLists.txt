# rampart::model - the ACTM model, scenarios, profiles, sensors, file formats.
# Depends on: rampart::io, Eigen, fmt, nlohmann_json. Used by every other module.
file(GLOB RAMPART_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)

# The paper case study is also the embedded default scenario: the JSON file is
# turned into a C++ source at build time (rebuilt when the JSON changes).
set(RAMPART_DEFAULT_SCENARIO ${PROJECT_SOURCE_DIR}/examples/paper_case_study/scenario.json)
set(RAMPART_DEFAULT_SCENARIO_CC ${CMAKE_CURRENT_BINARY_DIR}/default_scenario_json.cc)
add_custom_command(
  OUTPUT ${RAMPART_DEFAULT_SCENARIO_CC}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${RAMPART_DEFAULT_SCENARIO} -DOUTPUT=${RAMPART_DEFAULT_SCENARIO_CC}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_json.cmake
  DEPENDS ${RAMPART_DEFAULT_SCENARIO} ${CMAKE_CURRENT_SOURCE_DIR}/embed_json.cmake
  COMMENT "Embedding the default scenario (examples/paper_case_study/scenario.json)"
  VERBATIM)

add_library(rampart_model ${RAMPART_MODEL_SOURCES} ${RAMPART_DEFAULT_SCENARIO_CC})
add_library(rampart::model ALIAS rampart_model)
set_target_properties(rampart_model PROPERTIES EXPORT_NAME model OUTPUT_NAME rampart_model)
target_include_directories(rampart_model PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(rampart_model PUBLIC rampart_io Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json)
target_compile_options(rampart_model PRIVATE ${RAMPART_ARCH_FLAGS})
install(TARGETS rampart_model EXPORT rampartTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
