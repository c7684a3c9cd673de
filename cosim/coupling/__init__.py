"""The coupling layer: hosts (JSBSim, prescribed motion, a planned trajectory), the loop, the run log.

At every host step the loop passes the tow point's state to :meth:`CableModel.step` and the cable's
force back to the host (DESIGN.md section 4).
"""
