# tests/fuzz: targets are added here as they land.
