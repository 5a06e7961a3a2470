"""ikopt test suite."""
