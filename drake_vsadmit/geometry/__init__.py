"""Plain mathematics, no Drake systems: camera projection and the desired trajectory."""
