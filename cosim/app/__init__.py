"""The application layer: scenario files, one job module per command, output, plots, progress, the CLI."""

#: The sub-modules (imported on use: ``from cosim.app import *`` loads them all).
__all__ = [
    "animate_job",
    "cli",
    "equilibrium_job",
    "metrics_table",
    "output",
    "path_commands",
    "plan_job",
    "plots",
    "progress",
    "resources",
    "run_job",
    "run_report",
    "scenario",
    "scenario_schema",
    "sweep_definition",
    "sweep_files",
    "sweep_job",
    "sweep_plots",
    "wind_plan",
    "wind_plots",
]
