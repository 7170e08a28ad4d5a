"""The studies the commands run, as functions that return their results: the report's ch. 4 and
ch. 5, the energy study, the benchmark, the speed and learning benchmarks."""
