"""IK family: IK sampling at exemplars and propagation to cluster points (paper III-B)."""
