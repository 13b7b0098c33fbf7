"""Property-based fuzz tests of the scenario input paths (hypothesis)."""
