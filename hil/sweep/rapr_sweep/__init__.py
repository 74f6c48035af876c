"""rapr sweep: Monte Carlo robustness sweeps on Dask distributed (see hil/sweep/README.md)."""
