"""The bundled models (the paper's 3R arm, the 21-DOF human) and their generators."""
