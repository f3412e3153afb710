"""The engine: deck templates and their rendering, launching LIGGGHTS (serial or MPI) and watching
it, reading what it writes.
"""
