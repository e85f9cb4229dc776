"""Drake LeafSystems: thin wrappers with named ports over stewart_fapc.laws."""
