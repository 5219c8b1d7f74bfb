// softwalk-bench: timings of the real-time components on the HRP-4 model.
// Run with --benchmark_repetitions=N --benchmark_report_aggregates_only=true to get medians.
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
