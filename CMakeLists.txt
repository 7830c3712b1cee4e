cmake_minimum_required(VERSION 3.25)
project(loopsmith VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Identification and compensation of servo joints")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Tests and benchmarks default on only when loopsmith is the top-level project (as fmt does).
set(_loopsmith_top OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(_loopsmith_top ON)
endif()
option(LOOPSMITH_BUILD_TESTS "Build the tests" ${_loopsmith_top})
option(LOOPSMITH_BUILD_BENCH "Build the benchmarks" ${_loopsmith_top})
# scripts/fuzz.sh: the library and the fuzz targets only, with clang's libFuzzer, ASan and UBSan.
option(LOOPSMITH_FUZZ "Build the libFuzzer targets (clang) instead of the tools and tests" OFF)
option(LOOPSMITH_WERROR "Treat the project's warnings as errors" ON)
option(LOOPSMITH_PYTHON "Build the Python module where python3-dev and pybind11-dev are found" ON)
if(LOOPSMITH_FUZZ)
  set(LOOPSMITH_BUILD_TESTS OFF)
  set(LOOPSMITH_BUILD_BENCH OFF)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(NLopt 2.7 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(fmt 9 REQUIRED)
find_package(tomlplusplus 3.3 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(FastFloat REQUIRED)
find_package(Threads REQUIRED)
# libmatio (Debian's libmatio-dev) has no CMake package: found through its pkg-config file. The
# library is not linked but opened (dlopen) by its soname when a MAT-file is first read: linked, it
# and the 37 libraries behind it (HDF5, curl, GnuTLS, Kerberos...) are loaded by every tool at
# every start, 19 of the 22 ms a tool took to start, for a format few runs read.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
list(GET MATIO_LINK_LIBRARIES 0 _matio_library)
file(REAL_PATH "${_matio_library}" _matio_real)
execute_process(COMMAND "${CMAKE_OBJDUMP}" -p "${_matio_real}" OUTPUT_VARIABLE _matio_dynamic RESULT_VARIABLE _matio_rc)
string(REGEX MATCH "SONAME +([^ \n]+)" _matio_match "${_matio_dynamic}")
if(NOT _matio_rc EQUAL 0 OR NOT CMAKE_MATCH_1)
  message(FATAL_ERROR "the soname of ${_matio_real} could not be read with ${CMAKE_OBJDUMP}")
endif()
set(LOOPSMITH_MATIO_SONAME "${CMAKE_MATCH_1}")
message(STATUS "libmatio is opened at run time as ${LOOPSMITH_MATIO_SONAME}")

# Warnings as errors for the project's own targets only; never exported to consumers.
add_library(loopsmith_warnings INTERFACE)
target_compile_options(loopsmith_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${LOOPSMITH_WERROR}>:-Werror>
  # GCC 12 reports -Wrestrict inside libstdc++'s own std::string operator+ (GCC bug 105329).
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)

add_subdirectory(lib)
if(LOOPSMITH_FUZZ)
  add_subdirectory(tests/fuzz)
else()
  add_subdirectory(apps)
endif()

# The Python module, for Debian's python3 (whose numpy and pytest the tests use) where it is.
if(LOOPSMITH_PYTHON AND NOT LOOPSMITH_FUZZ)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "loopsmith: no Python module (python3-dev and pybind11-dev are needed)")
  endif()
endif()

foreach(sec 1 5 7)
  file(GLOB _pages "${PROJECT_SOURCE_DIR}/man/*.${sec}")
  install(FILES ${_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${sec})
endforeach()

include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/loopsmithConfig.cmake.in
  ${PROJECT_BINARY_DIR}/loopsmithConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/loopsmith)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/loopsmithConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/loopsmithConfig.cmake
              ${PROJECT_BINARY_DIR}/loopsmithConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/loopsmith)
install(EXPORT loopsmithTargets NAMESPACE loopsmith::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/loopsmith)

if(LOOPSMITH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
