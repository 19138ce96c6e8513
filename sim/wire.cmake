# Simulated devices on the wire: the wire server (pseudo-terminals, wire
# time, fault injection) and the Maestro and Dynamixel devices.
target_sources(swingspin_sim PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/src/wire/faults.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/wire/wire_server.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/wire/maestro_device.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/wire/dynamixel_table.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/wire/dynamixel_framing.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/wire/dynamixel_device.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/wire/dynamixel_instructions.cpp)
find_package(Threads REQUIRED)
target_link_libraries(swingspin_sim PUBLIC Threads::Threads)
