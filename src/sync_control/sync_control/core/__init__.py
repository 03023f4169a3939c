"""The pure control core: ring topology, coupling, laws, trajectories and plans (numpy only)."""
