# Benchmarks (placeholder until the benchmark programs land).
