"""The Python side of the project: an fmpy master of the FMUs and systems (`master`, `system`,
`metrics`, `output`, `plots`, `interface`; `cosim` calls the Rust master for what is written
once there), sweeps on Dask (`sweep`), and the studies that write the results (`studies`: the
reproduction of section V, other paths, the bench, the options beyond the paper, the master
schemes and libcosim). `python -m wmrharness` or `wmrharness` is its command
line."""
