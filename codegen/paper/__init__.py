"""The reproduction of the paper: its outcomes measured from the logs, its figures, the report.
This is the one package that names the shipped models."""
