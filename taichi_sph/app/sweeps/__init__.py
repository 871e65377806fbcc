"""Parameter sweeps: many runs of one scene, on a local process pool or a Ray cluster, with a
summary of their metrics and, on request, an ML training dataset of their trajectories.

- :mod:`.spec`: the sweep file (TOML) into a frozen :class:`~.spec.SweepSpec` and its members;
- :mod:`.member`: one member's run in a worker, its metrics and its ``result.json``;
- :mod:`.engines`: the local ``concurrent.futures`` process pool;
- :mod:`.ray_engine`: Ray, on this machine or a cluster of several nodes;
- :mod:`.summary`: the table (CSV, JSON) and the plot of metrics against parameters;
- :mod:`.dataset`: trajectories as an HDF5 dataset that LagrangeBench reads right;
- :mod:`.lagrangebench`: what LagrangeBench assumes of a dataset (codes, windows, statistics);
- :mod:`.command`: ``python -m taichi_sph sweep``.
"""
