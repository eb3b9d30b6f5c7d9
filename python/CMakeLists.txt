# The Python module galvaplan (pybind11; Debian's pybind11-dev and python3-numpy). Built into
# <build>/python/galvaplan, importable with PYTHONPATH=<build>/python; installed into
# <prefix>/lib/python3/dist-packages/galvaplan.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  # Debian's interpreter, where numpy, pytest, matplotlib and dask live.
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)

set(GALVAPLAN_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/galvaplan)
pybind11_add_module(_galvaplan src/module.cpp)
target_link_libraries(_galvaplan PRIVATE galvaplan::planners galvaplan::control
                      galvaplan::calibration galvaplan_cli_support galvaplan_warnings)
set_target_properties(_galvaplan PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${GALVAPLAN_PYTHON_DIR})
foreach(f __init__.py sweep.py)
  configure_file(galvaplan/${f} ${GALVAPLAN_PYTHON_DIR}/${f} COPYONLY)
endforeach()

set(GALVAPLAN_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/galvaplan)
install(TARGETS _galvaplan LIBRARY DESTINATION ${GALVAPLAN_PYTHON_INSTALL_DIR})
install(FILES galvaplan/__init__.py galvaplan/sweep.py DESTINATION ${GALVAPLAN_PYTHON_INSTALL_DIR})

if(GALVAPLAN_BUILD_TESTS)
  add_test(NAME Python.pytest
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(Python.pytest PROPERTIES TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;GALVAPLAN_SOURCE_DIR=${PROJECT_SOURCE_DIR};GALVAPLAN_CLI=$<TARGET_FILE:galvaplan_cli>")
endif()
