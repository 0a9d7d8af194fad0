"""Closed-loop simulation of the quadrotor through the generated controller artifacts."""
