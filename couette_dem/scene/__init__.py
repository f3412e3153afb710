"""A scene and everything derived from it: the validated configuration, the presets, the shipped
example scenes and the plan (the one place where a scene's numbers are computed).
"""
