# Warning and sanitizer settings applied per target (no global flags).

function(swingspin_target_defaults target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow
    -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Wnull-dereference
    -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
  if(SWINGSPIN_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(SWINGSPIN_SANITIZE)
    target_compile_options(${target} PRIVATE
      -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
    if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
      # GCC defines this under -fsanitize=address, clang 14 does not; the
      # code that adapts to the sanitizers (case counts, time budgets,
      # LeakSanitizer suppressions) tests it.
      target_compile_definitions(${target} PRIVATE __SANITIZE_ADDRESS__=1)
    endif()
  endif()
  if(SWINGSPIN_FUZZ)
    # Coverage instrumentation for libFuzzer in every target (the fuzz
    # targets link -fsanitize=fuzzer themselves; the sanitizer runtime
    # supplies the hooks to the other programs).
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()
