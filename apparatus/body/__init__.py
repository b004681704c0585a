"""Human body model: anthropometric dimensions and forward kinematics to the H36M skeleton."""
