"""CLI command modules (one per area), registered by ppnet.cli."""
