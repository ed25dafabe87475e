"""The action-conditional visuo-tactile model: presets, variants, the network."""
