# Benchmarks and the paper's experiments. Targets: bench, bench-quick.
.PHONY: bench bench-quick
bench: bench-cli
bench-quick:
