"""Reproductions of the thesis's tables and figures: each writes its section of REPRODUCTION.md."""
