"""Simulated GOLA-HRC station (seed 000): the Sawyer robot holding a breadboard, its board IK, and the learner."""
