"""Training the force regressor, and hyper-parameter search."""
