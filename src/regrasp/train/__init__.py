"""Training, DDP, cross-validation by object and Platt calibration."""
