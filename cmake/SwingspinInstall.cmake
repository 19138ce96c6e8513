# `cmake --install`: the libraries (static), their public headers, the
# `swingspin` program, the shipped rig files and sequences and the firmware
# bridge's images, laid out with GNUInstallDirs:
#
#   bin/swingspin
#   include/swingspin/<layer>/...        (bridge_protocol.h: include/swingspin/bridge_protocol)
#   lib/libswingspin_<layer>.a
#   lib/cmake/swingspin/                 find_package(swingspin): swingspin::<layer>
#   lib/pkgconfig/swingspin.pc
#   share/swingspin/{rigs,sequences,firmware}
#
# The installed program finds share/swingspin from its own folder
# (SWINGSPIN_DATA_FROM_BIN, apps/rig/include/swingspin/rig/data.hpp).
include(CMakePackageConfigHelpers)

set(_swingspin_config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/swingspin)
set(_swingspin_data_dir ${CMAKE_INSTALL_DATADIR}/swingspin)

# The library layers, each exported as swingspin::<layer>. The command-line
# libraries (swingspin_cli, swingspin_frames_cli) are the program's own and
# stay in the build tree.
set(_swingspin_libraries
  swingspin_core swingspin_bridge_protocol swingspin_drivers swingspin_sim
  swingspin_rigfile swingspin_sequence swingspin_readout_io swingspin_json
  swingspin_web swingspin_rig)
if(TARGET swingspin_firmware_sim)
  list(APPEND _swingspin_libraries swingspin_firmware_sim)
endif()
foreach(target IN LISTS _swingspin_libraries)
  string(REGEX REPLACE "^swingspin_" "" layer ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${layer})
endforeach()

install(TARGETS ${_swingspin_libraries}
  EXPORT swingspinTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS swingspin RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Public headers: every layer's include/ folder holds swingspin/<layer>/.
foreach(dir core drivers sim apps/rigfile apps/sequence apps/readout apps/json apps/web apps/rig)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
if(TARGET swingspin_firmware_sim)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/sim/firmware/include/
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endif()
install(FILES
  ${PROJECT_SOURCE_DIR}/firmware_bridge/protocol/bridge_protocol.h
  ${PROJECT_SOURCE_DIR}/firmware_bridge/protocol/bridge_pins.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/swingspin/bridge_protocol)

# The shipped data, where the installed program looks for it.
install(FILES
  ${PROJECT_SOURCE_DIR}/rigs/gimbal_yxy.toml
  ${PROJECT_SOURCE_DIR}/rigs/gimbal_yxy_maestro.toml
  ${PROJECT_SOURCE_DIR}/rigs/gimbal_yxy_dynamixel.toml
  ${PROJECT_SOURCE_DIR}/rigs/flexion_abduction_zxy.toml
  ${PROJECT_SOURCE_DIR}/rigs/README.md
  DESTINATION ${_swingspin_data_dir}/rigs)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/sequences/ DESTINATION ${_swingspin_data_dir}/sequences)
get_property(_swingspin_firmware GLOBAL PROPERTY SWINGSPIN_FIRMWARE_AVAILABLE)
if(_swingspin_firmware)
  get_property(_elf_328p GLOBAL PROPERTY SWINGSPIN_FIRMWARE_ELF_328P)
  get_property(_elf_2560 GLOBAL PROPERTY SWINGSPIN_FIRMWARE_ELF_2560)
  string(REGEX REPLACE "\\.elf$" ".hex" _hex_328p ${_elf_328p})
  string(REGEX REPLACE "\\.elf$" ".hex" _hex_2560 ${_elf_2560})
  install(FILES ${_elf_328p} ${_elf_2560} ${_hex_328p} ${_hex_2560}
          DESTINATION ${_swingspin_data_dir}/firmware)
endif()

# find_package(swingspin): the targets, and the dependencies they carry.
install(EXPORT swingspinTargets
  NAMESPACE swingspin::
  FILE swingspinTargets.cmake
  DESTINATION ${_swingspin_config_dir})
# What the config file re-finds: the static libraries carry their private
# links too, pkg-config imported targets among them.
set(SWINGSPIN_CONFIG_SIMAVR_BY_PKGCONFIG FALSE)
if(TARGET swingspin_firmware_sim)
  get_property(_simavr_by_pkgconfig GLOBAL PROPERTY SWINGSPIN_SIMAVR_BY_PKGCONFIG)
  if(_simavr_by_pkgconfig)
    set(SWINGSPIN_CONFIG_SIMAVR_BY_PKGCONFIG TRUE)
  endif()
endif()
set(SWINGSPIN_CONFIG_DATA_DIR ${_swingspin_data_dir})
configure_package_config_file(
  ${PROJECT_SOURCE_DIR}/cmake/swingspinConfig.cmake.in
  ${PROJECT_BINARY_DIR}/swingspinConfig.cmake
  INSTALL_DESTINATION ${_swingspin_config_dir}
  PATH_VARS SWINGSPIN_CONFIG_DATA_DIR)
write_basic_package_version_file(
  ${PROJECT_BINARY_DIR}/swingspinConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${PROJECT_BINARY_DIR}/swingspinConfig.cmake
  ${PROJECT_BINARY_DIR}/swingspinConfigVersion.cmake
  DESTINATION ${_swingspin_config_dir})

# pkg-config: one package, every layer (static libraries, most dependent
# first), with the Debian packages' own .pc files for the dependencies.
set(SWINGSPIN_PC_LIBS
  "-lswingspin_rig -lswingspin_web -lswingspin_json -lswingspin_readout_io -lswingspin_rigfile -lswingspin_sequence")
if(TARGET swingspin_firmware_sim)
  string(APPEND SWINGSPIN_PC_LIBS " -lswingspin_firmware_sim")
endif()
string(APPEND SWINGSPIN_PC_LIBS
  " -lswingspin_drivers -lswingspin_sim -lswingspin_bridge_protocol -lswingspin_core")
set(SWINGSPIN_PC_EXTRA_LIBS "-lgpiod -pthread")
if(TARGET swingspin_firmware_sim)
  # simavr's own .pc needs libelf's, which Debian 12 does not always have.
  string(PREPEND SWINGSPIN_PC_EXTRA_LIBS "-lsimavr ")
endif()
# The prefix from the .pc file's own folder: right wherever the tree is
# installed (cmake --install --prefix), as pkgconf reads ${pcfiledir}.
file(RELATIVE_PATH SWINGSPIN_PC_PREFIX_FROM_PCFILEDIR
     ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" SWINGSPIN_PC_PREFIX_FROM_PCFILEDIR "${SWINGSPIN_PC_PREFIX_FROM_PCFILEDIR}")
configure_file(${PROJECT_SOURCE_DIR}/cmake/swingspin.pc.in ${PROJECT_BINARY_DIR}/swingspin.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/swingspin.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
