# rampart::sumo - the SUMO bridge (docs/sumo.md): export a scenario to SUMO, run it,
# convert its outputs, import any SUMO corridor. Only the program and tests/sumo link it.
# Depends on: rampart::model, rampart::io.
file(GLOB RAMPART_SUMO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
rampart_library(sumo ${RAMPART_SUMO_SOURCES})
target_link_libraries(rampart_sumo PUBLIC rampart_model rampart_io)
