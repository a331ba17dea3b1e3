// What every benchmark of `lamina bench ...` shares (each prints what it measured;
// docs/BENCHMARKS.md gives each figure with its command): core::percentile (the one percentile),
// core::self_executable with core::ChildProcess (the runs in other processes), raw_endpoint.hpp
// (the one raw Fast DDS baseline endpoint), core::make_params (parameter sets in code) and
// print (their printf-formatted tables into the verb's output stream). Each benchmark is an
// Options struct and run_bench_<name> in include/lamina/bench/; apps/lamina/bench.cpp binds
// them to the command line.
#pragma once

#include <ostream>

namespace lamina::bench {

// printf-style formatting into `out`.
void print(std::ostream& out, const char* format, ...) __attribute__((format(printf, 2, 3)));

}  // namespace lamina::bench
