"""Self-supervised data collection: cylinder fitting, the trial protocol, local and Ray workers."""
