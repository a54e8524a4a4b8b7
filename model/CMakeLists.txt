# rampart::model - the ACTM model, scenarios, profiles, sensors, file formats.
# Depends on: Eigen, fmt, nlohmann_json. Used by every other module.
file(GLOB RAMPART_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(rampart_model ${RAMPART_MODEL_SOURCES})
add_library(rampart::model ALIAS rampart_model)
set_target_properties(rampart_model PROPERTIES EXPORT_NAME model OUTPUT_NAME rampart_model)
target_include_directories(rampart_model PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(rampart_model PUBLIC Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json)
target_compile_options(rampart_model PRIVATE ${RAMPART_ARCH_FLAGS})
install(TARGETS rampart_model EXPORT rampartTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
