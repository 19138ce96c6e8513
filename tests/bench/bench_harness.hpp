// The timed loop and registration options shared by every benchmark of
// swingspin_bench.
#pragma once

#include <cassert>
#include <cstdlib>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench_inputs.hpp"

namespace swingspin::bench {

/// Times `op` on case after case of `cases` (kInputCount of them, cycled
/// through in order); each result is kept by DoNotOptimize so the work
/// cannot be dropped. `sides_agree` is the comparison's check of its sides
/// on these inputs, done before: when false the benchmark is skipped with
/// an error rather than timing a computation that gives other answers.
/// Never inlined, so that callgrind can count exactly this loop
/// (tools/bench --instructions); `op` is inlined into it.
template <class Case, class Op>
[[gnu::noinline]] void time_over_cases(benchmark::State& state, const std::vector<Case>& cases,
                                       bool sides_agree, Op op) {
  assert(cases.size() == kInputCount);
  if (!sides_agree) {
    state.SkipWithError("the sides of this comparison disagree on its inputs");
    return;
  }
  Cursor cursor;
  for ([[maybe_unused]] auto _ : state) {
    auto out = op(cases[cursor.next()]);
    benchmark::DoNotOptimize(out);
  }
}

/// With SWINGSPIN_BENCH_ITERATIONS=N in the environment every benchmark runs
/// exactly N iterations (one run, no estimation rounds), so that an
/// instruction count under callgrind can be divided by a known number of
/// operations (tools/bench --instructions). Without it Google Benchmark
/// picks the count from --benchmark_min_time as usual.
inline void apply_bench_options(benchmark::internal::Benchmark* b) {
  const char* env = std::getenv("SWINGSPIN_BENCH_ITERATIONS");
  if (env != nullptr && *env != '\0') {
    const long long n = std::stoll(env);
    if (n > 0) {
      b->Iterations(static_cast<benchmark::IterationCount>(n));
    }
  }
}

}  // namespace swingspin::bench
