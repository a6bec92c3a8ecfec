# simulator/
