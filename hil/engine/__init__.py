"""The bench engine client (docs/engine.md)."""
