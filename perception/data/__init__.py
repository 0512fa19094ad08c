"""Data sets: format, generation in the simulator, splits, augmentation, stress perturbations."""
