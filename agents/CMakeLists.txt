# agents/
