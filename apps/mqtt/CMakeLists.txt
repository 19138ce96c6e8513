# swingspin::mqtt: a station on an MQTT broker (docs/MQTT.md). A station
# publishes its samples, its status (retained, with the broker's last will
# saying offline) and its events under swingspin/<station>/; a remote
# station's samples are read back as a sample source. Debian's libmosquitto
# (libmosquitto-dev), the Eclipse Mosquitto project's C client: the same
# project as the broker the tests run, MQTT 5 reason codes (a refused
# password, a topic outside the ACL), its own network thread and
# reconnection with backoff.
find_package(Threads REQUIRED)
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto>=2.0)

add_library(swingspin_mqtt STATIC
  src/broker.cpp
  src/class_watch.cpp
  src/client.cpp
  src/remote_source.cpp
  src/station.cpp
  src/station_sink.cpp)
add_library(swingspin::mqtt ALIAS swingspin_mqtt)
target_include_directories(swingspin_mqtt PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swingspin_mqtt
  PUBLIC swingspin::core swingspin::rig nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::MOSQUITTO Threads::Threads)
swingspin_target_defaults(swingspin_mqtt)
