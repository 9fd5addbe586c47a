"""Studies over a :class:`~pkmcli.robot.Robot`: maps and batches of poses,
sensitivity, fitting, compensation, regression against a baseline,
benchmarks and the OpenSees cross-check."""
