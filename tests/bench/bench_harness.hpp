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

/// The work of one operation, out of line, so that callgrind can count
/// exactly it in benchmarks whose timed loop does more than the operation
/// (a manually timed tick, a plan cycled through its cases; tools/bench
/// --instructions counts inside `counted` and inside time_over_cases, which
/// therefore never call one another).
template <class Op>
[[gnu::noinline]] auto counted(Op&& op) {
  return op();
}

/// Iteration counts for an instruction count (tools/bench --instructions):
///  - SWINGSPIN_BENCH_CYCLES=k: every benchmark runs exactly k cycles
///    through its inputs, `cycle` iterations each (kInputCount for the
///    benchmarks of time_over_cases), one run, no estimation rounds, so that
///    the difference between two counts can be divided by a known number of
///    operations;
///  - SWINGSPIN_BENCH_ITERATIONS=N: exactly N iterations (wins over the
///    cycles).
/// Without either, Google Benchmark picks the count from
/// --benchmark_min_time as usual.
inline void apply_bench_options_with_cycle(benchmark::internal::Benchmark* b,
                                           benchmark::IterationCount cycle) {
  const auto read = [](const char* name) -> long long {
    const char* env = std::getenv(name);
    return env != nullptr && *env != '\0' ? std::stoll(env) : 0;
  };
  if (const long long n = read("SWINGSPIN_BENCH_ITERATIONS"); n > 0) {
    b->Iterations(static_cast<benchmark::IterationCount>(n));
  } else if (const long long k = read("SWINGSPIN_BENCH_CYCLES"); k > 0) {
    b->Iterations(static_cast<benchmark::IterationCount>(k) * cycle);
  }
}

/// For Apply(): benchmarks over kInputCount cases.
inline void apply_bench_options(benchmark::internal::Benchmark* b) {
  apply_bench_options_with_cycle(b, static_cast<benchmark::IterationCount>(kInputCount));
}

/// For Apply(): benchmarks whose inputs repeat every Cycle iterations.
template <benchmark::IterationCount Cycle>
void apply_bench_options_cycle(benchmark::internal::Benchmark* b) {
  apply_bench_options_with_cycle(b, Cycle);
}

}  // namespace swingspin::bench
