"""The application layer: scenario files, one job module per command, output, plots, progress, the CLI."""
