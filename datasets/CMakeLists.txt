# datasets/: labelled dataset generation (DESIGN.md: sweeps, sharding, manifests). Not built yet;
# until it is, datasets are made with GNU parallel over `torsio sim` (README, "Running at scale").
