# agents/formation: targets are added here as they land.
