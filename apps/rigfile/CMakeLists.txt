# swingspin::rigfile: rig description files (TOML, toml++) -> RigDescription.
find_package(tomlplusplus REQUIRED)

add_library(swingspin_rigfile STATIC
  src/devices.cpp
  src/rig_edit.cpp
  src/rigfile.cpp
  src/toml_fields.cpp)
add_library(swingspin::rigfile ALIAS swingspin_rigfile)
target_include_directories(swingspin_rigfile PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swingspin_rigfile
  PUBLIC swingspin::core
  PRIVATE tomlplusplus::tomlplusplus)
# The source tree's rigs/, the fallback of default_rig_path() when the
# executable does not sit in an installed layout.
# The installed rigs (cmake/SwingspinInstall.cmake) are looked for first:
# share/swingspin/rigs seen from the executable's folder.
target_compile_definitions(swingspin_rigfile PRIVATE
  SWINGSPIN_DATA_FROM_BIN="${SWINGSPIN_DATA_FROM_BIN}"
  SWINGSPIN_SOURCE_RIGS_DIR="${PROJECT_SOURCE_DIR}/rigs")
swingspin_target_defaults(swingspin_rigfile)

