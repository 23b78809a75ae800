"""Dispersion campaigns: Monte Carlo flights of one base scenario with dispersed fields.

Core modules (no rclpy): `fields` (which scenario fields may be dispersed), `spec` (the
campaign file and its validation), `sampling` (run i's scenario from (seed, i)), `results`
(runs.csv rows), `statistics` (summary.json), `report` (report.md and its figures).
Shell: `engine` (one flight through the chosen engine), `orchestrate` (the runs as Ray tasks),
`cli` (`./scripts/campaign`).
"""
