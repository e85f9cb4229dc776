"""Data package: the platform SDF model (shipped in the wheel as stewart_fapc.sdf)."""
