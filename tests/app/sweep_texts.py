"""Sweep definitions shared by the bad-input and fault tests of tests/app."""

#: A three-case plan sweep of the default scenario (drogue radius 9, 10, 11 m).
PLAN_SWEEP = """
name = "hardening"
scenario = "paper_circle.toml"
mode = "plan"
[fixed]
"simulation.duration_s" = 32.0
[grid]
"path.radius_m" = [9.0, 10.0, 11.0]
"""
