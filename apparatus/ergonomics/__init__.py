"""Ergonomic scoring: skeleton, joint angles, RULA, continuous CAP, ergonomic index."""
