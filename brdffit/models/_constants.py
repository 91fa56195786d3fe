"""Constants the registry and the JAX evaluation share."""

HORIZON = 1e-12  # cosines at or below this count as grazing (θ = 90° from degrees has cos θ = 6e-17)
