# The tool wrapper every app shares (exit codes, --help/--version, stdout checks).
add_library(loopsmith_app STATIC common/tool.cpp common/loop_compensator.cpp common/titan_setup.cpp common/confidence.cpp)
target_include_directories(loopsmith_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(loopsmith_app PUBLIC loopsmith::core CLI11::CLI11 fmt::fmt PRIVATE FastFloat::fast_float loopsmith_warnings)
target_compile_definitions(loopsmith_app PRIVATE LOOPSMITH_VERSION="${PROJECT_VERSION}")

function(loopsmith_tool name)
  add_executable(${name} ${name}/main.cpp)
  target_link_libraries(${name} PRIVATE loopsmith_app loopsmith_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

loopsmith_tool(nichols)
loopsmith_tool(qft-drive)
loopsmith_tool(design-comp)
loopsmith_tool(df-limitcycle)
loopsmith_tool(servo-run)
loopsmith_tool(sweep)
loopsmith_tool(fit-plant)
loopsmith_tool(tune-basesensor)

# The example I/O process for --io udp (recipes/udp_peer.cpp); built, not installed.
add_executable(loopsmith-udp-peer ${PROJECT_SOURCE_DIR}/recipes/udp_peer.cpp)
target_link_libraries(loopsmith-udp-peer PRIVATE loopsmith::core loopsmith_warnings)
set_target_properties(loopsmith-udp-peer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
