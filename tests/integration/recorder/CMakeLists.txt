# tests/integration/recorder: targets are added here as they land.
