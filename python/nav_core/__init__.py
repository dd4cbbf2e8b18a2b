"""nav_core: learning-based robot navigation that stays safe."""
