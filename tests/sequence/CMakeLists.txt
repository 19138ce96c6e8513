# Sequence scripts: the example files against independent rotation
# matrices, the relative steps, and every error with its line and word.
swingspin_gtest(sequence_tests sequence_test.cpp)
target_link_libraries(sequence_tests PRIVATE swingspin::sequence)
target_compile_definitions(sequence_tests PRIVATE
  SWINGSPIN_SEQUENCES_DIR="${PROJECT_SOURCE_DIR}/sequences")
