"""Encoders, shared embedding and affine heads (paper appendix, "Network architectures")."""
