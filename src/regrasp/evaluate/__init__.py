"""Robot grasp evaluation: episodes, the paper's Table 2 with Wilson intervals."""
