"""Models of the chain: native assumed modes, Exudyn ANCF and floating frame."""
