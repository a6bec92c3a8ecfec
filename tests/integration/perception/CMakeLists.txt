# Perception in the loop and the live viewer over real processes (brids_launch, the nodes),
# loopback-only, domain ids 170..179.
