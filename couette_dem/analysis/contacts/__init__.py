"""Analysis of contact forces: the snapshots' pairs and walls, the strong network and fabric, the
force distribution against the fiber bundle model.
"""
