"""Code mypy must reject through the stubs (python:mypy checks it fails)."""
import vireskill

task = vireskill.Task(42, "x")  # id must be a str
steps: int = vireskill.Plan(["a"]).steps  # a list of str, not an int
frames: int = vireskill.Rollout().frames  # a list of Frame
depth: str = vireskill.Rollout().frames[0].depth_mm  # an array or None
