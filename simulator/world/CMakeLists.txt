# simulator/world/
