"""Node-graph harness (lockstep, in-process or multi-process), the fly main job and the post-flight report."""
