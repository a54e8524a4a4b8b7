# rampart::io - the base layer: InputError, whole-file reads with a size limit, atomic
# file and directory outputs (one transaction for several outputs), the JSON object
# reader, the CSV table reader with its time-column checks, and running programs.
# Depends on: fmt, nlohmann_json. Used by every other module.
file(GLOB RAMPART_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(rampart_io ${RAMPART_IO_SOURCES})
add_library(rampart::io ALIAS rampart_io)
set_target_properties(rampart_io PROPERTIES EXPORT_NAME io OUTPUT_NAME rampart_io)
target_include_directories(rampart_io PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(rampart_io PUBLIC fmt::fmt nlohmann_json::nlohmann_json)
target_compile_options(rampart_io PRIVATE ${RAMPART_ARCH_FLAGS})
install(TARGETS rampart_io EXPORT rampartTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
