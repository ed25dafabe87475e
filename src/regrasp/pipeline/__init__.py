"""The whole pipeline in one run folder: `regrasp demo` and `regrasp report`."""
