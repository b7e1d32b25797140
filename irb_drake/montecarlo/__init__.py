"""The Monte Carlo study through the singularities (``irb-drake study``): trajectories, metrics, chunks, the
Parquet dataset, execution in process or on Dask, the report and the scaling measurement."""
