"""Assembly family: the C-space path Ξ from the LL-GTSP tour and stored sub-paths (paper III-D/E)."""
