"""Benchmarks of the derivation, the kernels and the simulations (`make bench`)."""
