# A program outside swingspin's build, built against an installed swingspin
# the way any other project would: find_package(swingspin) and a namespaced
# target. tests/consumer/install_consumer_test.sh builds it against a staged
# install; it is not part of swingspin's own build.
cmake_minimum_required(VERSION 3.25)
project(swingspin_consumer LANGUAGES CXX)

find_package(swingspin 0.1 REQUIRED)

add_executable(swingspin_consumer main.cpp)
target_link_libraries(swingspin_consumer PRIVATE swingspin::rig)
# The package says where its data is: the installed rig files.
target_compile_definitions(swingspin_consumer PRIVATE
  SWINGSPIN_CONSUMER_RIG="${swingspin_DATA_DIR}/rigs/gimbal_yxy.toml")
