"""The code of the one-off studies in eval/studies/ (their results are in docs/reports/)."""
