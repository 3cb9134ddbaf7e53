"""Sampler family: surface points p, normals n and isoline values φ (paper III-A a)."""
