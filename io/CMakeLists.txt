# rampart::io - the base layer: InputError, whole-file reads with a size limit, atomic
# file and directory outputs (one transaction for several outputs), the JSON object
# reader, the CSV table reader with its time-column checks, and running programs.
# Depends on: fmt, nlohmann_json. Used by every other module.
file(GLOB RAMPART_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
rampart_library(io ${RAMPART_IO_SOURCES})
target_link_libraries(rampart_io PUBLIC fmt::fmt nlohmann_json::nlohmann_json)
