# swingspin::json: the one JSON encoder of the core's types (rotations,
# vectors, frames, swing/spin, ISB angles, the globe, the helical axis), the
# readout sample every producer writes (`readout --json`, the browser view's
# events) and the report of a move (`drive --json`, `demo --json`), and the
# strict parsers `swingspin frames` reads its requests with. The schema is
# docs/JSON.md. nlohmann-json (Debian's nlohmann-json3-dev).
add_library(swingspin_json STATIC
  src/core_json.cpp
  src/parse_json.cpp
  src/report_json.cpp
  src/sample_json.cpp)
add_library(swingspin::json ALIAS swingspin_json)
target_include_directories(swingspin_json PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swingspin_json
  PUBLIC swingspin::core swingspin::readout_io nlohmann_json::nlohmann_json)
swingspin_target_defaults(swingspin_json)
