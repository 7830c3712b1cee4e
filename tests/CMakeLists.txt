find_package(Catch2 2.13 REQUIRED)
include(Catch)

add_library(loopsmith_catch_main OBJECT catch_main.cpp)
target_link_libraries(loopsmith_catch_main PUBLIC Catch2::Catch2)
# Catch2's own runner is not what the tests test: built plain and unoptimized, it costs a tenth
# of the sanitizer build instead of a minute and a half of it.
target_compile_options(loopsmith_catch_main PRIVATE -O0 $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-sanitize=all>)

# One executable per area, mirroring lib/ (tests/<area>/<concept>_test.cpp).
function(loopsmith_test_area area)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cpp)
  if(NOT _sources)
    return()
  endif()
  add_executable(${area}_tests ${_sources})
  target_link_libraries(${area}_tests PRIVATE loopsmith_catch_main loopsmith::core loopsmith_warnings)
  target_include_directories(${area}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/lib/src)
  target_compile_definitions(${area}_tests PRIVATE LOOPSMITH_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  # -w NoTests: a ctest entry whose name Catch cannot match (a ';' cuts a discovered name) fails
  # instead of passing on no test at all.
  catch_discover_tests(${area}_tests TEST_PREFIX "${area}: " EXTRA_ARGS -w NoTests PROPERTIES TIMEOUT 300)
endfunction()

foreach(area detail lti model io analysis design report runtime sim ident repro)
  loopsmith_test_area(${area})
endforeach()
if(TARGET io_tests)
  target_link_libraries(io_tests PRIVATE tomlplusplus::tomlplusplus PkgConfig::MATIO)  # the MAT tests write their files
endif()

add_subdirectory(apps)
add_subdirectory(fuzz)
if(LOOPSMITH_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TARGET runtime_tests)
  target_link_libraries(runtime_tests PRIVATE loopsmith::runtime)
endif()

# The install and a consumer project that finds it.
add_test(NAME "install: find_package(loopsmith) in a consumer project"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/run_install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties("install: find_package(loopsmith) in a consumer project" PROPERTIES TIMEOUT 300)

# The report: the main job into a scratch folder, its HTML page rendered in headless Chromium.
add_test(NAME "report: the main job's HTML report renders in headless Chromium"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report/run_report_test.sh ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR})
set_tests_properties("report: the main job's HTML report renders in headless Chromium" PROPERTIES TIMEOUT 600)

# The malformed-input corpus through every tool that reads files, in four groups that ctest
# runs side by side (five hundred tool runs, two minutes in one piece under the sanitizers).
foreach(group analysis files chain logs)
  add_test(NAME "malformed inputs (${group}): exit 2 naming the file, nothing left behind"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/malformed/run_malformed.sh ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR}/data
                   ${CMAKE_CURRENT_SOURCE_DIR}/apps/servo-run/inputs/eq1_gains.toml ${group})
  set_tests_properties("malformed inputs (${group}): exit 2 naming the file, nothing left behind" PROPERTIES TIMEOUT 600 COST 30)
endforeach()
# Bare numbers and misspelled units on every flag that carries a quantity (loopsmith(7), UNITS).
add_test(NAME "flags: a bare number or a misspelled unit on any quantity flag is exit 2 naming the flag"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/malformed/run_malformed.sh ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR}/data
                 ${CMAKE_CURRENT_SOURCE_DIR}/apps/servo-run/inputs/eq1_gains.toml flags)
set_tests_properties("flags: a bare number or a misspelled unit on any quantity flag is exit 2 naming the flag"
                     PROPERTIES TIMEOUT 600 COST 20)

# The layers: every include of the library runs down them (ARCHITECTURE.md).
add_test(NAME "layers: the library's includes run one way"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.sh ${PROJECT_SOURCE_DIR}/lib)

# The numerics against independent references in mpmath (80 digits): Debian's python3 with
# python3-numpy and python3-mpmath (scripts/install-deps.sh installs them).
find_program(LOOPSMITH_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT LOOPSMITH_PYTHON3)
  find_program(LOOPSMITH_PYTHON3 python3 REQUIRED)
endif()
add_test(NAME "numerics: 1000 random loops of degree 3 to 20, continuous and sampled, against mpmath"
         COMMAND ${LOOPSMITH_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/numerics/margins_reference.py ${PROJECT_BINARY_DIR}/bin/nichols 1000 1)
set_tests_properties("numerics: 1000 random loops of degree 3 to 20, continuous and sampled, against mpmath"
                     PROPERTIES TIMEOUT 1800 COST 100)
add_test(NAME "numerics: sweep sim of a degree-21 plant against an exact modal simulation in mpmath"
         COMMAND ${LOOPSMITH_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/numerics/sim_reference.py ${PROJECT_BINARY_DIR}/bin/sweep)
add_test(NAME "numerics: servo-run --io sim of a degree-20 plant against an independent closed-loop simulation in mpmath"
         COMMAND ${LOOPSMITH_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/numerics/servo_run_reference.py ${PROJECT_BINARY_DIR}/bin
                 ${PROJECT_SOURCE_DIR}/data)

# The Python module (where it is built): pytest against the tools' own output.
if(TARGET loopsmith_python)
  add_test(NAME "python: the module gives the tools' figures, numpy in and out, the tools' errors (pytest)"
           COMMAND ${LOOPSMITH_PYTHON3} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties("python: the module gives the tools' figures, numpy in and out, the tools' errors (pytest)"
                       PROPERTIES ENVIRONMENT
                       "PYTHONPATH=${PROJECT_BINARY_DIR}/python;LOOPSMITH_BIN=$<TARGET_FILE_DIR:nichols>;LOOPSMITH_DATA=${PROJECT_SOURCE_DIR}/data")
  add_test(NAME "python: recipes/python-margins.py fails the script on a short margin"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/python/run_recipe_test.sh ${LOOPSMITH_PYTHON3} ${PROJECT_BINARY_DIR}/python
                   ${PROJECT_SOURCE_DIR})
endif()

# Two tools, one loop: nichols and qft-drive on a gain file find the figures design-comp recorded
# for its sections (fit, matched, prewarped Tustin).
add_test(NAME "apps: a gain file is checked as it runs, as design-comp recorded it"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/apps/gain_file_record_test.sh ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR}/data
                 ${LOOPSMITH_PYTHON3})
