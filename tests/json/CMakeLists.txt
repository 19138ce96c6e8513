# The one JSON encoder of the core's types (apps/json, swingspin::json): the
# core's values, the readout sample (schema 2) and the move reports, on
# values known by hand; the strict readers of `swingspin frames`.
swingspin_gtest(json_tests
  core_json_test.cpp
  report_json_test.cpp
  sample_json_test.cpp)
target_link_libraries(json_tests PRIVATE swingspin::json)
