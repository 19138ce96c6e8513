# apps: the libraries above the simulator (rig files, sequences, recordings,
# JSON, the browser view, the rig layer) and the `swingspin` command line.

add_subdirectory(rigfile)   # swingspin::rigfile: rig files (TOML)
add_subdirectory(sequence)  # swingspin::sequence: sequence scripts
add_subdirectory(readout)   # swingspin::readout_io: calibration files, recordings
add_subdirectory(json)      # swingspin::json: the JSON encoder of the core's types
add_subdirectory(web)       # swingspin::web: the browser view (server and page)
add_subdirectory(rig)       # swingspin::rig: sessions, sample sources, loop, calibration
add_subdirectory(mqtt)      # swingspin::mqtt: stations on an MQTT broker
add_subdirectory(swingspin) # the command line: swingspin::frames_cli, swingspin::cli, swingspin
if(SWINGSPIN_PYTHON)
  add_subdirectory(python)  # swingspin::python: the Python module `swingspin`
endif()
