# Python's unittest, run with Debian's python3 (not whichever python3 is
# first on PATH): `swingspin replay`'s exports, plot, checks and browser
# view end to end, and the Python module (apps/python) against the command
# line and against rotations worked by hand.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter)

add_test(NAME python.replay_cli
  COMMAND ${Python_EXECUTABLE} -m unittest -v test_replay_cli
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.replay_cli PROPERTIES
  ENVIRONMENT "SWINGSPIN_BIN=$<TARGET_FILE:swingspin>;SWINGSPIN_TEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data;PYTHONDONTWRITEBYTECODE=1"
  TIMEOUT 300)

if(TARGET swingspin_python)
  add_test(NAME python.module
    COMMAND ${Python_EXECUTABLE} -m unittest -v test_module
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python.module PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SWINGSPIN_BIN=$<TARGET_FILE:swingspin>;SWINGSPIN_TEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data;SWINGSPIN_SOURCE_DIR=${PROJECT_SOURCE_DIR};SWINGSPIN_VERSION=${PROJECT_VERSION};PYTHONDONTWRITEBYTECODE=1"
    TIMEOUT 300)
endif()
