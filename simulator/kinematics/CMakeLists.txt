# simulator/kinematics/
