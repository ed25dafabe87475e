"""Grasping policies behind one interface: learned (model + planner), cylinder, random."""
