"""semgrasp.grasps: Grasp geometry, grasp maps and anchors, and the output codecs behind which
they encode, decode and compute their loss.
"""
