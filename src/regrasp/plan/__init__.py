"""Regrasp planning: candidate sampling, random search and CEM, objectives, fast scoring."""
