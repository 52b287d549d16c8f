"""Many runs at once: parameter and Monte Carlo sweeps on dask, the benchmark, and the reference results the
fmi-cross-check layout wants."""
