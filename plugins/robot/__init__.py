"""Robot family: RobotSpec producers (generated UVMS, user URDF) and the kinematics library."""
