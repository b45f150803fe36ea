"""findpath: the Liapunov findpath problem as RL environments."""
