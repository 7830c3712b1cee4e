# Fuzz targets of every reader. In the normal build each is linked with
# replay_main.cpp and run by ctest over its corpus (seeds and every input a fuzzer found);
# scripts/fuzz.sh builds them with clang's libFuzzer and ASan/UBSan and fuzzes each for a while.
set(LOOPSMITH_FUZZ_TARGETS log_csv plant_set compensator gain_file udp_packet basesensor_gains)
if(NOT LOOPSMITH_FUZZ)
  add_library(loopsmith_fuzz_replay_main OBJECT replay_main.cpp)  # compiled once for the six
  target_link_libraries(loopsmith_fuzz_replay_main PRIVATE loopsmith_warnings)
endif()
foreach(target ${LOOPSMITH_FUZZ_TARGETS})
  if(LOOPSMITH_FUZZ)
    add_executable(${target}_fuzz ${target}_fuzz.cpp)
    target_compile_options(${target}_fuzz PRIVATE -fsanitize=fuzzer)
    target_link_options(${target}_fuzz PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${target}_fuzz PRIVATE loopsmith::core)
  else()
    add_executable(${target}_replay ${target}_fuzz.cpp $<TARGET_OBJECTS:loopsmith_fuzz_replay_main>)
    target_link_libraries(${target}_replay PRIVATE loopsmith::core loopsmith_warnings)
    add_test(NAME "fuzz: ${target} corpus replays without a crash"
             COMMAND ${target}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  endif()
endforeach()
