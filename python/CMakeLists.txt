# The Python module `loopsmith` (loopsmith_module.cpp), built into build/python/ and installed
# where the Python it was built for finds it under the install prefix: with the default prefix
# /usr/local on Debian, /usr/local/lib/python3.X/dist-packages (on sys.path).
# NO_EXTRAS: no link-time optimization (a serial LTO pass of its own over one file) and no strip.
pybind11_add_module(loopsmith_python MODULE NO_EXTRAS loopsmith_module.cpp)
set_target_properties(loopsmith_python PROPERTIES OUTPUT_NAME loopsmith
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(loopsmith_python PRIVATE loopsmith::core $<BUILD_INTERFACE:loopsmith_warnings>)

execute_process(
  COMMAND ${Python3_EXECUTABLE} -c
          "import sysconfig as s\nif 'posix_local' in s.get_scheme_names():\n  print(s.get_path('platlib', 'posix_local', {'platbase': '/usr', 'base': '/usr'})[len('/usr/local/'):])\nelse:\n  print(s.get_path('platlib', 'posix_prefix', {'platbase': '', 'base': ''}).lstrip('/'))"
  OUTPUT_VARIABLE _site OUTPUT_STRIP_TRAILING_WHITESPACE)
set(LOOPSMITH_PYTHON_INSTALL_DIR "${_site}" CACHE STRING "where the Python module is installed, under the prefix")
install(TARGETS loopsmith_python LIBRARY DESTINATION ${LOOPSMITH_PYTHON_INSTALL_DIR})
