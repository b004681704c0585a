"""Apparatus: everything that touches a robot, a worker or a sensor, simulated or real.

`apparatus` never imports `study`; the study runner talks to it only through the
interfaces in :mod:`apparatus.interface`.
"""
