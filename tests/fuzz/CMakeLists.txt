# Fuzz targets (docs/FUZZING.md): one program per parser of what a device
# or a file supplies, written against public APIs and the test suite's
# device models.
#
#  - With SWINGSPIN_FUZZ (the fuzz preset: clang, ASan + UBSan, libFuzzer):
#    each is a libFuzzer program, and `fuzz.<name>` (label fuzz) runs it for
#    SWINGSPIN_FUZZ_SECONDS from its seeds, its regressions and what earlier
#    runs of this build tree found (build-fuzz/fuzz/corpus/<name>).
#  - Otherwise each runs every seed and regression input once
#    (`fuzz_replay.<name>`, label fuzz-replay) in the normal suite.
#
# Seeds: tests/fuzz/corpus/<name> (written by fuzz_make_seeds from the
# project's own examples, encoders and device models) and, for the text
# formats, the project's own folders (rigs/, sequences/, examples/).
# Regressions: tests/fuzz/regressions/<name>, the inputs of every crash
# found (each also a named test in the suite).
set(SWINGSPIN_FUZZ_SECONDS 15 CACHE STRING "Seconds each fuzz target runs under ctest -L fuzz")

set(fuzz_dir ${CMAKE_CURRENT_SOURCE_DIR})
# tools/fuzz reads the targets from here: NAME|PROGRAM|INPUT DIRS.
if(SWINGSPIN_FUZZ)
  file(WRITE ${CMAKE_BINARY_DIR}/fuzz/targets.txt "")
endif()

# swingspin_fuzz_target(NAME SOURCE LIBS... [SEEDS dir...])
function(swingspin_fuzz_target name source)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "LIBS;SEEDS")
  set(target fuzz_${name})
  if(SWINGSPIN_FUZZ)
    add_executable(${target} ${source})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${target} ${source} ${fuzz_dir}/replay_main.cpp)
  endif()
  target_include_directories(${target} PRIVATE ${fuzz_dir} ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${target} PRIVATE ${arg_LIBS})
  target_compile_definitions(${target} PRIVATE
    SWINGSPIN_FUZZ_RIGS_DIR="${PROJECT_SOURCE_DIR}/rigs")
  swingspin_target_defaults(${target})
  set(inputs)
  foreach(dir ${fuzz_dir}/corpus/${name} ${fuzz_dir}/regressions/${name} ${arg_SEEDS})
    if(EXISTS ${dir})
      list(APPEND inputs ${dir})
    endif()
  endforeach()
  if(SWINGSPIN_FUZZ)
    # The first folder is where libFuzzer writes what it finds: in the
    # build tree, never the source tree.
    set(work ${CMAKE_BINARY_DIR}/fuzz/corpus/${name})
    file(MAKE_DIRECTORY ${work} ${CMAKE_BINARY_DIR}/fuzz/artifacts)
    add_test(NAME fuzz.${name}
      COMMAND ${target} -max_total_time=${SWINGSPIN_FUZZ_SECONDS} -timeout=30 -rss_limit_mb=2048
              -print_final_stats=1 -artifact_prefix=${CMAKE_BINARY_DIR}/fuzz/artifacts/${name}-
              ${work} ${inputs})
    set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz)
    list(JOIN inputs " " input_list)
    file(APPEND ${CMAKE_BINARY_DIR}/fuzz/targets.txt
      "${name}|${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${target}|${input_list}\n")
  else()
    add_test(NAME fuzz_replay.${name} COMMAND ${target} ${inputs})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS fuzz-replay)
  endif()
endfunction()

swingspin_fuzz_target(dynamixel_status dynamixel_status_fuzz.cpp LIBS swingspin::drivers)
swingspin_fuzz_target(dynamixel_bus dynamixel_bus_fuzz.cpp LIBS swingspin::drivers)
swingspin_fuzz_target(maestro_reply maestro_reply_fuzz.cpp LIBS swingspin::drivers)
swingspin_fuzz_target(maestro_bus maestro_bus_fuzz.cpp LIBS swingspin::drivers)
swingspin_fuzz_target(bno055_protocol bno055_protocol_fuzz.cpp LIBS swingspin::drivers)
swingspin_fuzz_target(bno055_sensor bno055_sensor_fuzz.cpp LIBS swingspin::drivers)
swingspin_fuzz_target(bno055_profile bno055_profile_fuzz.cpp LIBS swingspin::drivers)
swingspin_fuzz_target(hid_report hid_report_fuzz.cpp LIBS swingspin::drivers)
swingspin_fuzz_target(bridge_frame bridge_frame_fuzz.cpp LIBS swingspin::drivers)
swingspin_fuzz_target(bridge_bus bridge_bus_fuzz.cpp LIBS swingspin::drivers)
swingspin_fuzz_target(rig_file rig_file_fuzz.cpp LIBS swingspin::rigfile
  SEEDS ${PROJECT_SOURCE_DIR}/rigs)
swingspin_fuzz_target(sequence sequence_fuzz.cpp LIBS swingspin::sequence
  SEEDS ${PROJECT_SOURCE_DIR}/sequences)
swingspin_fuzz_target(recording recording_fuzz.cpp LIBS swingspin::readout_io)
swingspin_fuzz_target(calibration_file calibration_file_fuzz.cpp LIBS swingspin::readout_io)
swingspin_fuzz_target(frames_json frames_json_fuzz.cpp LIBS swingspin::frames_cli
  SEEDS ${PROJECT_SOURCE_DIR}/examples)
swingspin_fuzz_target(mqtt_message mqtt_message_fuzz.cpp LIBS swingspin::mqtt)
swingspin_fuzz_target(mqtt_class_view mqtt_class_view_fuzz.cpp LIBS swingspin::mqtt)
swingspin_fuzz_target(planner_controller planner_controller_fuzz.cpp
  LIBS swingspin::core swingspin::rigfile)

# Writes the seed corpora (tests/fuzz/corpus) from the project's own
# examples: `build/bin/fuzz_make_seeds tests/fuzz/corpus`.
add_executable(fuzz_make_seeds make_seeds.cpp)
target_include_directories(fuzz_make_seeds PRIVATE ${fuzz_dir} ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(fuzz_make_seeds PRIVATE swingspin::drivers swingspin::readout_io)
swingspin_target_defaults(fuzz_make_seeds)
