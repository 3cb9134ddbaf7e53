"""Collision family: the obstacle model (SDF grid or exact fcl) and the CollisionChecker."""
