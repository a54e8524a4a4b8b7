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

rampart_library(model ${RAMPART_MODEL_SOURCES} ${RAMPART_DEFAULT_SCENARIO_CC})
target_link_libraries(rampart_model PUBLIC rampart_io Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json)
