"""The planning layer: drogue paths and blends, the flatness inverse, replay, towplane limits, the planner."""
