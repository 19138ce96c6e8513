# Stations on an MQTT broker (apps/mqtt): the URL, credentials and names
# (mqtt_unit_tests), and a station against a real mosquitto started by the
# test on a free loopback port with passwords and an ACL, read by
# mosquitto_sub (mqtt_broker_tests). Debian's mosquitto and
# mosquitto-clients (tools/setup); without them the broker tests fail and
# the log says so: they never skip.
swingspin_gtest(mqtt_unit_tests broker_url_test.cpp class_roster_test.cpp remote_message_test.cpp)
target_link_libraries(mqtt_unit_tests PRIVATE swingspin::mqtt)

swingspin_gtest(mqtt_broker_tests station_test.cpp)
target_link_libraries(mqtt_broker_tests PRIVATE swingspin::mqtt)

# The command line: `readout --mqtt` read by mosquitto_sub, against its own
# --json lines; the last will on kill -9.
add_test(NAME mqtt_readout_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_readout_e2e.sh $<TARGET_FILE:swingspin>)
set_tests_properties(mqtt_readout_e2e PROPERTIES TIMEOUT 300)

# `mirror --from`: a student's arm published by `readout --mqtt` in one
# process drives the simulated model in another, within 1.5x of the
# in-process mirror's rms error; a lost stream holds the model.
add_test(NAME mqtt_mirror_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_mirror_e2e.sh $<TARGET_FILE:swingspin>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(mqtt_mirror_e2e PROPERTIES TIMEOUT 300)

# `drive --mqtt --station`: the moves, the stop on Ctrl-C and the model's
# pose published, read by mosquitto_sub.
add_test(NAME mqtt_station_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_station_e2e.sh $<TARGET_FILE:swingspin>)
set_tests_properties(mqtt_station_e2e PROPERTIES TIMEOUT 300)

# `demo --mqtt` and `sim --mqtt` read by mosquitto_sub; a bad --mqtt option
# refused before any device is opened (drive, mirror, demo, sim); the broker
# killed and restarted on the same port under a running sim.
add_test(NAME mqtt_commands_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_commands_e2e.sh $<TARGET_FILE:swingspin>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(mqtt_commands_e2e PROPERTIES TIMEOUT 300)

# TLS: a CA and the broker's certificate made with openssl at test time, a
# mosquitto with a TLS listener; readout --mqtt mqtts:// --mqtt-ca gets its
# samples through, a wrong CA (or none) is refused naming the CA.
add_test(NAME mqtt_tls_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_tls_e2e.sh $<TARGET_FILE:swingspin>)
set_tests_properties(mqtt_tls_e2e PROPERTIES TIMEOUT 300)

# `view --mqtt`: the class view's event stream, fed by mosquitto_pub (samples
# with their station's name, the last will marks offline, silence stale,
# garbage dropped and counted), read by curl.
add_test(NAME mqtt_view_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_view_e2e.sh $<TARGET_FILE:swingspin>)
set_tests_properties(mqtt_view_e2e PROPERTIES TIMEOUT 300)

# The class page in headless Chromium (Debian's chromium, playwright-core
# from apps/web/page's lock file): a card per station with its state and
# angles, the large view's arm where the quaternion says.
find_program(SWINGSPIN_NODE node)
add_test(NAME mqtt_view_browser
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_view_browser.sh $<TARGET_FILE:swingspin>
          ${SWINGSPIN_NODE} ${PROJECT_SOURCE_DIR}/apps/web/page/node_modules /usr/bin/chromium)
set_tests_properties(mqtt_view_browser PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
