"""auvmpc host package: plant, disturbances, trajectories, scenarios,
controllers (the C double-loop MPC through cffi and two baselines), metrics,
plots and the command line (``python -m auvmpc``)."""

__version__ = "0.1.0"
