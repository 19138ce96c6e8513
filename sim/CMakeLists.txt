# swingspin::sim: simulated devices (arrives with the shoulder-model issue).
add_library(swingspin_sim INTERFACE)
add_library(swingspin::sim ALIAS swingspin_sim)
target_link_libraries(swingspin_sim INTERFACE swingspin::core)
