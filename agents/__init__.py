"""Agents: classical baselines, evaluation with stick-slip metrics, and (next) training."""
