"""The studies the demo runs, each writing a folder of results: `reproduce` (section V and its
two comparisons), `robustness` (the bench), `beyond` (options beyond the paper), `tools`
(master schemes and libcosim)."""
