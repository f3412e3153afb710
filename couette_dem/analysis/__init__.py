"""What the engine (or an experiment) measured, analysed: the torque, the bed's profile and order,
the contact forces; and the HDF5 files they are stored in.
"""
