# The firmware bridge's host side: BridgeBus (ServoBus), its frame layer,
# and BridgeImu (its raw IMU stream) on the wire protocol shared with the
# firmware (swingspin::bridge_protocol, defined in firmware_bridge/).
target_sources(swingspin_drivers PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/src/bridge_link.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/bridge_imu.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/bridge_bus.cpp)
target_link_libraries(swingspin_drivers PUBLIC swingspin::bridge_protocol)
