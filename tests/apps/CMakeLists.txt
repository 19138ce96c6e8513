# The `swingspin` command line (apps/swingspin) in process, and the binary
# end to end.

# `swingspin frames`, one file per subcommand and one for the contract they
# share (docs/FRAMES_CLI.md), and the binary through a pipe.
swingspin_gtest(frames_cli_tests
  frames_contract_test.cpp
  frames_decompose_test.cpp
  frames_ratio_test.cpp
  frames_rotate_test.cpp
  frames_solve_test.cpp)
target_link_libraries(frames_cli_tests PRIVATE swingspin::frames_cli)
add_test(NAME frames_cli_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/frames_e2e.sh $<TARGET_FILE:swingspin>
          ${PROJECT_SOURCE_DIR}/examples)

# `readout`, `replay` and `calibrate`: the terminal frame, the display loop
# (JSON lines, record and replay, a terminal), the calibration's prompts,
# the command lines and the exit statuses. (The sources, the loop and the
# procedure themselves: tests/rig.)
swingspin_gtest(readout_cli_tests
  calibrate_cmd_test.cpp
  keep_files_test.cpp
  readout_cmd_test.cpp
  readout_loop_test.cpp
  readout_view_test.cpp
  track_report_test.cpp)
target_link_libraries(readout_cli_tests PRIVATE swingspin::cli)
target_compile_definitions(readout_cli_tests PRIVATE SWINGSPIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The binary as a user runs it: live readout on the simulated rig (JSON, text,
# a pseudo-terminal), record and replay, calibrate, and the errors.
add_test(NAME readout_app_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readout_e2e.sh $<TARGET_FILE:swingspin>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(readout_app_e2e PROPERTIES TIMEOUT 300)

# A lesson as a teacher runs it: checked whole before anything moves,
# `--check` on every shipped rig with every shipped sequence and the demo,
# large joint travel announced, errors as JSON, a sequence on stdin, and the
# demo twice in a row over `swingspin sim`'s Dynamixel bus.
add_test(NAME lesson_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lesson_e2e.sh $<TARGET_FILE:swingspin>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(lesson_e2e PROPERTIES TIMEOUT 600)

# `drive --recording` as a user runs it: a readout recording checked and
# played on the in-process simulated rig.
add_test(NAME playback_app_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/playback_e2e.sh $<TARGET_FILE:swingspin>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(playback_app_e2e PROPERTIES TIMEOUT 300)

# `swingspin mirror` as a user runs it: in process, and over ptys (`swingspin
# sim --student-arm`: a student's BNO055 and the model's Maestro).
add_test(NAME mirror_app_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mirror_e2e.sh $<TARGET_FILE:swingspin>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(mirror_app_e2e PROPERTIES TIMEOUT 300)

# `jog`: the step-key rule and the session's jog move in process, and the
# binary on a pseudo-terminal driven with keys.
swingspin_gtest(jog_cli_tests
  jog_keys_test.cpp
  jog_pty_test.cpp)
target_link_libraries(jog_cli_tests PRIVATE swingspin::cli)
target_compile_definitions(jog_cli_tests PRIVATE
  SWINGSPIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SWINGSPIN_BIN="$<TARGET_FILE:swingspin>")
add_dependencies(jog_cli_tests swingspin)
