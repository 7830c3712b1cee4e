find_package(benchmark REQUIRED)
# Benchmarks are built with the tests but run by hand (scripts/bench.sh), never by ctest:
# timings belong in the notes as medians, not in pass/fail tests.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${_benches})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE loopsmith::core benchmark::benchmark loopsmith_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()
# The process benchmark runs the built tools on the bundled logs.
target_compile_definitions(process_bench PRIVATE LOOPSMITH_BIN_DIR="${PROJECT_BINARY_DIR}/bin"
                           LOOPSMITH_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
