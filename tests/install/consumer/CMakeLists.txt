# A consumer of an installed loopsmith (fmt's find-package-test): it must find the package and
# link both libraries.
cmake_minimum_required(VERSION 3.25)
project(loopsmith_consumer CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(loopsmith REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE loopsmith::core loopsmith::runtime)
