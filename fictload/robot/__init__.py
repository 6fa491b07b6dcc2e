"""Robot models: DH tables, the fictitious-joint extension, DH -> URDF, Pinocchio models."""
