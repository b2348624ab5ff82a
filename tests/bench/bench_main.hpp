#pragma once
// The main() of each benchmark program: `--smoke` (taken out before Google Benchmark sees the
// arguments) registers tiny runs for ctest; without it the runs whose figures docs/benchmarks.md
// records. `registerBenchmarks(smoke)` is the program's own.

#include <benchmark/benchmark.h>

#include <cstring>

void registerBenchmarks(bool smoke);
/// Called after the runs, with the reporter's output done (e.g. to print ratios). May be empty.
void afterBenchmarks();

inline int benchmarkMain(int argc, char** argv, benchmark::BenchmarkReporter* reporter = nullptr) {
    bool smoke = false;
    int kept = 1;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--smoke") == 0)
            smoke = true;
        else
            argv[kept++] = argv[i];
    }
    argc = kept;
    registerBenchmarks(smoke);
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    if (reporter)
        benchmark::RunSpecifiedBenchmarks(reporter);
    else
        benchmark::RunSpecifiedBenchmarks();
    afterBenchmarks();
    benchmark::Shutdown();
    return 0;
}
