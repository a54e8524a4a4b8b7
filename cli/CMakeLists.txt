# The `rampart` program: one executable, one file per subcommand (cmd_*.cc).
file(GLOB RAMPART_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(rampart ${RAMPART_CLI_SOURCES})
target_link_libraries(rampart PRIVATE rampart_model rampart_sdp ${RAMPART_DESIGN_TARGET}
  ${RAMPART_VERIFY_TARGET} CLI11::CLI11 fmt::fmt)
target_compile_options(rampart PRIVATE ${RAMPART_ARCH_FLAGS})
install(TARGETS rampart EXPORT rampartTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
