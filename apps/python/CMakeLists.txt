# swingspin::python: the Python module `swingspin` (pybind11 from Debian),
# built against Debian's own interpreter (/usr/bin/python3), not whichever
# python3 comes first on PATH, so that the module imports in the python3 a
# Debian 12 machine has. The build puts it in build/python (tests and the
# README set PYTHONPATH there); `cmake --install` puts it where Debian's
# python3 finds it (SWINGSPIN_PYTHON_INSTALL_DIR, below).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 REQUIRED CONFIG)

pybind11_add_module(swingspin_python MODULE NO_EXTRAS
  src/module.cpp
  src/core_bindings.cpp
  src/recording_bindings.cpp
  src/rig_bindings.cpp)
add_library(swingspin::python ALIAS swingspin_python)
set_target_properties(swingspin_python PROPERTIES
  OUTPUT_NAME swingspin
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(swingspin_python PRIVATE
  swingspin::rig swingspin::frames_cli swingspin::readout_io swingspin::core)
target_compile_definitions(swingspin_python PRIVATE SWINGSPIN_VERSION="${PROJECT_VERSION}")
# The project's static libraries that the module links are compiled
# position-independent for a shared object (-fPIC; Debian's gcc otherwise
# compiles them -fPIE, for programs, which a shared object cannot hold).
# -fno-semantic-interposition keeps their calls within a library as direct
# and inlinable as under -fPIE, so the programs that link them lose nothing.
# Their symbols stay out of the module's dynamic symbol table.
function(_swingspin_pic target)
  get_target_property(_type ${target} TYPE)
  get_target_property(_imported ${target} IMPORTED)
  if(_imported OR NOT _type STREQUAL "STATIC_LIBRARY")
    return()
  endif()
  get_target_property(_done ${target} SWINGSPIN_PIC)
  if(_done)
    return()
  endif()
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON SWINGSPIN_PIC ON)
  target_compile_options(${target} PRIVATE -fno-semantic-interposition)
  get_target_property(_deps ${target} LINK_LIBRARIES)
  foreach(_dep IN LISTS _deps)
    if(TARGET ${_dep})
      get_target_property(_real ${_dep} ALIASED_TARGET)
      if(_real)
        set(_dep ${_real})
      endif()
      _swingspin_pic(${_dep})
    endif()
  endforeach()
endfunction()
foreach(_lib swingspin_rig swingspin_frames_cli swingspin_readout_io swingspin_core)
  _swingspin_pic(${_lib})
endforeach()
target_link_options(swingspin_python PRIVATE -Wl,--exclude-libs,ALL)
swingspin_target_defaults(swingspin_python)
# pybind11's headers trip -Wshadow and -Wconversion; they are system headers
# here (the module's own code keeps every warning).
target_include_directories(swingspin_python SYSTEM PRIVATE ${pybind11_INCLUDE_DIRS})

# The type stubs beside the module (editors and type checkers read them).
add_custom_command(TARGET swingspin_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/swingspin.pyi
          ${PROJECT_BINARY_DIR}/python/swingspin.pyi
  VERBATIM)

# Where Debian's python3 looks, chosen at install time (the prefix of
# `cmake --install --prefix`): /usr/lib/python3/dist-packages,
# /usr/local/lib/python3.X/dist-packages, the user's
# ~/.local/lib/python3.X/site-packages; any other prefix gets
# lib/python3.X/site-packages, which PYTHONPATH names (README).
# SWINGSPIN_PYTHON_INSTALL_DIR (relative to the prefix) overrides it.
set(SWINGSPIN_PYTHON_INSTALL_DIR "" CACHE STRING
    "Where cmake --install puts the Python module, relative to the prefix (empty: Debian's)")
set(_py_version python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR})
install(CODE "
  set(_dir \"${SWINGSPIN_PYTHON_INSTALL_DIR}\")
  if(_dir STREQUAL \"\")
    if(CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
      set(_dir lib/python3/dist-packages)
    elseif(CMAKE_INSTALL_PREFIX STREQUAL \"/usr/local\")
      set(_dir lib/${_py_version}/dist-packages)
    else()
      set(_dir lib/${_py_version}/site-packages)
    endif()
  endif()
  file(INSTALL \"$<TARGET_FILE:swingspin_python>\" \"${CMAKE_CURRENT_SOURCE_DIR}/swingspin.pyi\"
       DESTINATION \"\${CMAKE_INSTALL_PREFIX}/\${_dir}\")
")
