"""Stage 2: relation factor graph over R_ij and loopy BP -> relation marginals B(R_ij)."""
