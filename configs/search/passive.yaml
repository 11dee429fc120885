# The Passive Single-View baseline: one answer from the start view.
method: passive
