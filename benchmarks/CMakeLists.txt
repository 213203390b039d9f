# benchmarks: added with the solver benchmarks
