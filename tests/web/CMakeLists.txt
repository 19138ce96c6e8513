# The browser view (apps/web): the server over real sockets (web_tests),
# and the page in a real browser: headless Chromium (Debian's chromium)
# driven by Playwright (playwright-core from apps/web/page's lock file),
# against web_test_server, a view fed by a known motion.
swingspin_gtest(web_tests
  event_stream_test.cpp
  listen_address_test.cpp
  publisher_test.cpp
  web_view_hostile_test.cpp
  web_view_test.cpp)
target_link_libraries(web_tests PRIVATE swingspin::web swingspin::json PkgConfig::CPP_HTTPLIB)
target_compile_definitions(web_tests PRIVATE SWINGSPIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The commands that serve the view (`demo --web`, `readout --web`), the
# real binary read over HTTP.
add_test(NAME web_commands_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web_commands_e2e.sh $<TARGET_FILE:swingspin>)
set_tests_properties(web_commands_e2e PROPERTIES TIMEOUT 300)

# `mirror --web`: the real binary's event stream, read as the page reads it.
swingspin_gtest(web_mirror_tests mirror_web_test.cpp)
target_link_libraries(web_mirror_tests PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(web_mirror_tests PRIVATE SWINGSPIN_BIN="$<TARGET_FILE:swingspin>")
add_dependencies(web_mirror_tests swingspin)

add_executable(web_test_server web_test_server.cpp)
target_link_libraries(web_test_server PRIVATE swingspin::web swingspin::rig)
swingspin_target_defaults(web_test_server)

# Needs /usr/bin/chromium and apps/web/page/node_modules (npm ci); without
# them the test fails and says what to install: it never skips.
find_program(SWINGSPIN_NODE node)
set(browser_artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
if(SWINGSPIN_NODE)
  # The page's logic (stream states, plotted history, number format) in Node.
  add_test(NAME web_page_logic
    COMMAND ${SWINGSPIN_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/page_logic.test.mjs)
  add_test(NAME web_browser
    COMMAND ${SWINGSPIN_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.mjs
            --server $<TARGET_FILE:web_test_server>
            --node-modules ${PROJECT_SOURCE_DIR}/apps/web/page/node_modules
            --chromium /usr/bin/chromium
            --artifacts ${browser_artifacts})
else()
  foreach(name web_page_logic web_browser)
    add_test(NAME ${name}
      COMMAND sh -c "echo '${name}: FAIL: node (Node.js 18 or later) was not found when configuring' >&2; exit 1")
  endforeach()
endif()
# Alone: software-rendered WebGL takes both cores, and its frame-rate check
# should not compete with other tests.
set_tests_properties(web_browser PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
