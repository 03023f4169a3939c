"""The pure control core on numpy and Pinocchio: ring topology, coupling, laws, trajectories and plans."""
