# The `swingspin` command line: option parsing, printing and terminal
# handling over the rig layer (swingspin::rig). Built as libraries so that
# the tests drive the commands in process.

# `swingspin frames` (JSON lines over the core).
add_library(swingspin_frames_cli STATIC
  frames_cmd.cpp)
add_library(swingspin::frames_cli ALIAS swingspin_frames_cli)
target_include_directories(swingspin_frames_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(swingspin_frames_cli PUBLIC swingspin::core swingspin::json)
swingspin_target_defaults(swingspin_frames_cli)

# The other commands.
add_library(swingspin_cli STATIC
  calibrate_cmd.cpp
  demo_cmd.cpp
  devices_cmd.cpp
  drive_cmd.cpp
  jog_cmd.cpp
  jog_input.cpp
  jog_keys.cpp
  mirror_cmd.cpp
  mqtt_options.cpp
  playback_cmd.cpp
  readout_cmd.cpp
  readout_loop.cpp
  readout_view.cpp
  replay_cmd.cpp
  report.cpp
  sim_cmd.cpp
  source_cli.cpp
  track_report.cpp
  view_cmd.cpp
  web_options.cpp)
add_library(swingspin::cli ALIAS swingspin_cli)
target_include_directories(swingspin_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(swingspin_cli PUBLIC
  swingspin::rig swingspin::web swingspin::mqtt swingspin::json CLI11::CLI11 nlohmann_json::nlohmann_json)
swingspin_target_defaults(swingspin_cli)

add_executable(swingspin main.cpp)
target_link_libraries(swingspin PRIVATE swingspin::frames_cli swingspin::cli CLI11::CLI11)
swingspin_target_defaults(swingspin)
