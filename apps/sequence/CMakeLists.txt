# swingspin::sequence: sequence scripts (targets and waits for the shoulder
# model, in the text format of sequences/README.md).
add_library(swingspin_sequence STATIC src/sequence.cpp)
add_library(swingspin::sequence ALIAS swingspin_sequence)
target_include_directories(swingspin_sequence PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swingspin_sequence PUBLIC swingspin::core)
swingspin_target_defaults(swingspin_sequence)
