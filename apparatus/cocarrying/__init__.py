"""Seed 001's ergo-interactive co-carrying: demonstration data and the Riemannian DMP."""
