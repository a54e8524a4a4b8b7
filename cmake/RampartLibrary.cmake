# rampart_library(NAME SOURCES... [NO_INSTALL]): the library of one module, as every module
# declares it: target rampart_NAME with the alias rampart::NAME and export name NAME, the
# public headers of include/, the portable ISA flags (RAMPART_ARCH_FLAGS) and, unless
# NO_INSTALL, installed into the exported package (rampartTargets). The caller adds its
# dependencies with target_link_libraries.
function(rampart_library name)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "NO_INSTALL" "" "")
  set(target rampart_${name})
  add_library(${target} ${ARG_UNPARSED_ARGUMENTS})
  add_library(rampart::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME ${target})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(${target} PRIVATE ${RAMPART_ARCH_FLAGS})
  if(NOT ARG_NO_INSTALL)
    install(TARGETS ${target} EXPORT rampartTargets
      ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  endif()
endfunction()
