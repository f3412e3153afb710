"""A run: its folder, its provenance, resuming it, and the orchestration from a scene to its trace."""
