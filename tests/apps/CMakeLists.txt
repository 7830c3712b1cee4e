add_executable(golden_diff golden_diff.cpp)
target_link_libraries(golden_diff PRIVATE loopsmith_warnings)

# Every folder tests/apps/<tool>/<case>/ with a `cmd` file is one ctest test.
file(GLOB _tools LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(tool_dir ${_tools})
  if(NOT IS_DIRECTORY ${tool_dir})
    continue()
  endif()
  get_filename_component(tool ${tool_dir} NAME)
  file(GLOB _cases LIST_DIRECTORIES true ${tool_dir}/*)
  foreach(case_dir ${_cases})
    if(EXISTS ${case_dir}/cmd)
      get_filename_component(case ${case_dir} NAME)
      add_test(NAME "apps: ${tool} ${case}"
               COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_case.sh $<TARGET_FILE_DIR:${tool}>
                       ${PROJECT_SOURCE_DIR}/data ${case_dir} $<TARGET_FILE:golden_diff>)
      set_tests_properties("apps: ${tool} ${case}" PROPERTIES TIMEOUT 120)
      # The slow ones first (ctest starts the highest COST first): the tools that simulate or
      # synthesize for tens of seconds under the sanitizers should not be the last to start.
      if(tool MATCHES "^(tune-basesensor|design-comp)$")
        set_tests_properties("apps: ${tool} ${case}" PROPERTIES COST 20)
      endif()
    endif()
  endforeach()
endforeach()

# The man page documents every flag the tool accepts.
foreach(tool nichols qft-drive design-comp df-limitcycle servo-run fit-plant tune-basesensor)
  add_test(NAME "apps: ${tool} man page lists every flag"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_man_flags.sh $<TARGET_FILE:${tool}>
                   ${PROJECT_SOURCE_DIR}/man/${tool}.1)
endforeach()
add_test(NAME "apps: sweep man page lists every flag"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_man_flags.sh $<TARGET_FILE:sweep> ${PROJECT_SOURCE_DIR}/man/sweep.1
                 plan sim analyze)

# servo-run as a process: replay, SIGINT, SIGHUP.
add_test(NAME "apps: servo-run replay, SIGINT and SIGHUP"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/servo_run_process_test.sh $<TARGET_FILE_DIR:servo-run> ${PROJECT_SOURCE_DIR}/data
                 ${CMAKE_CURRENT_SOURCE_DIR}/servo-run/inputs/eq1_gains.toml)
set_tests_properties("apps: servo-run replay, SIGINT and SIGHUP" PROPERTIES TIMEOUT 60)

# A whole arm: six joints in one loop (sim, replay, udp against the example peer), the fault
# policies, and the base-sensor gain file on the simulated Titan II against tune-basesensor.
add_test(NAME "apps: servo-run on an arm: six joints, faults, udp version 2, base-sensor joints"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/servo_run_arm_test.sh $<TARGET_FILE_DIR:servo-run> ${PROJECT_SOURCE_DIR}/data
                 ${CMAKE_CURRENT_SOURCE_DIR}/servo-run/inputs/eq1_gains.toml)
set_tests_properties("apps: servo-run on an arm: six joints, faults, udp version 2, base-sensor joints" PROPERTIES TIMEOUT 120)

# A signal while an output is written leaves nothing behind.
add_test(NAME "apps: a signal while writing leaves no temporary file"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/signal_cleanup_test.sh $<TARGET_FILE:nichols> ${PROJECT_SOURCE_DIR}/data)
set_tests_properties("apps: a signal while writing leaves no temporary file" PROPERTIES TIMEOUT 300 COST 50)

# An output that is an input, or two outputs that are one file: refused before any work.
add_test(NAME "apps: an output that is an input, or two outputs in one file, is refused"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/output_paths_test.sh $<TARGET_FILE_DIR:nichols> ${PROJECT_SOURCE_DIR}/data
                 ${CMAKE_CURRENT_SOURCE_DIR}/servo-run/inputs/eq1_gains.toml)

# Logs from MATLAB files: a bundled log as v5 and v7.3 MAT-files gives what its CSV gives.
add_executable(csv_to_mat ${PROJECT_SOURCE_DIR}/tests/tools/csv_to_mat.cpp)
target_link_libraries(csv_to_mat PRIVATE loopsmith::core PkgConfig::MATIO)
add_test(NAME "apps: MAT-file logs (v5, v7.3) give the fit, response and replay of their CSV"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mat_logs_test.sh $<TARGET_FILE_DIR:nichols> $<TARGET_FILE:csv_to_mat>
                 ${PROJECT_SOURCE_DIR}/data ${CMAKE_CURRENT_SOURCE_DIR}/servo-run/inputs/eq1_gains.toml)

# The fleet recipe (recipes/fleet-check.sh): GNU parallel over a folder of plant sets and logs.
add_test(NAME "recipes: fleet-check over plant sets and logs with GNU parallel, merged worst first"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fleet_check_test.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE_DIR:nichols>)
set_tests_properties("recipes: fleet-check over plant sets and logs with GNU parallel, merged worst first" PROPERTIES TIMEOUT 120)

# Margins with error bars: 50 seeded identifications of plant 1, the 95 % intervals' coverage.
add_test(NAME "apps: nichols and qft-drive --confidence cover the true plant's figures over 50 seeded fits"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/confidence_coverage_test.sh $<TARGET_FILE_DIR:nichols> ${PROJECT_SOURCE_DIR}/data)
set_tests_properties("apps: nichols and qft-drive --confidence cover the true plant's figures over 50 seeded fits" PROPERTIES TIMEOUT 600)

# Operating conditions as named groups: the worst case per group.
add_test(NAME "apps: nichols and qft-drive give each operating condition's worst case"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/conditions_test.sh $<TARGET_FILE_DIR:nichols> ${PROJECT_SOURCE_DIR}/data
                 ${CMAKE_CURRENT_SOURCE_DIR}/nichols/inputs/conditions_plants.toml)

# The plant set's friction ([plant.friction]) read by df-limitcycle, flags overriding.
add_test(NAME "apps: df-limitcycle takes each plant's friction from the plant set, the flags overriding"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/friction_plant_set_test.sh $<TARGET_FILE_DIR:df-limitcycle> ${PROJECT_SOURCE_DIR}/data
                 ${CMAKE_CURRENT_SOURCE_DIR}/df-limitcycle/inputs/friction_plants.toml)

# fit-plant --friction: d and r from logs with known friction, into the plant set df-limitcycle reads.
add_test(NAME "apps: fit-plant --friction recovers the friction of sweep sim's logs into the plant set df-limitcycle reads"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/friction_fit_test.sh $<TARGET_FILE_DIR:fit-plant> ${PROJECT_SOURCE_DIR}/data)

# fit-plant --hydraulic: the linearization of a hydraulic joint from its log, where the linear fit is far off.
add_test(NAME "apps: fit-plant --hydraulic writes a hydraulic joint's linearization within 3 %"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hydraulic_fit_test.sh $<TARGET_FILE_DIR:fit-plant> ${PROJECT_SOURCE_DIR}/data)

# The predicted cycle against a hunting log of the same rig (df-limitcycle --against), and the
# friction read back from it (--hunt).
add_test(NAME "apps: df-limitcycle --against: the cycle predicted from the fitted friction is the hunting log's within 10 %"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hunting_check_test.sh $<TARGET_FILE_DIR:df-limitcycle> ${PROJECT_SOURCE_DIR}/data)
set_tests_properties("apps: df-limitcycle --against: the cycle predicted from the fitted friction is the hunting log's within 10 %"
                     PROPERTIES TIMEOUT 600)

# design-comp --confidence: the design meets the specs with that probability, as nichols and
# qft-drive --confidence judge its gain file; qft-drive's templates from the regions.
add_test(NAME "apps: design-comp --confidence designs for the regions; nichols and qft-drive --confidence pass its gain file"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/design_confidence_test.sh $<TARGET_FILE_DIR:design-comp> ${PROJECT_SOURCE_DIR}/data)
set_tests_properties("apps: design-comp --confidence designs for the regions; nichols and qft-drive --confidence pass its gain file"
                     PROPERTIES TIMEOUT 600)

# Nonlinear distortion in a stepped sine: a deadzone's harmonics above the noise, fit-plant says where.
add_test(NAME "apps: sweep analyze measures the harmonics above the noise; fit-plant says where a log is not linear"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/distortion_test.sh $<TARGET_FILE_DIR:sweep> ${PROJECT_SOURCE_DIR}/data)

# Sweeps at several levels: the paper's diagnosis (hysteresis-type against area-less) on friction and a deadzone.
add_test(NAME "apps: sweep plan --levels and analyze --diagnose tell friction (hysteresis) from a deadzone (area-less)"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/levels_test.sh $<TARGET_FILE_DIR:sweep> ${PROJECT_SOURCE_DIR}/data)
