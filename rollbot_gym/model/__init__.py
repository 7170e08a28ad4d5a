"""The robot's physics: its parameters, the MuJoCo models and the report's analytic model (ch. 3).

The bottom layer: it imports nothing else of the package.
"""
