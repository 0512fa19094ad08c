"""Metrics, baselines, evaluation runs, plots, the model card and the latency bench."""
