# agents/teleop: targets are added here as they land.
