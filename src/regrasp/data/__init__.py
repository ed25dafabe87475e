"""The grasp dataset: HDF5 shards, their schema, a lazy PyTorch reader and splits by object."""
