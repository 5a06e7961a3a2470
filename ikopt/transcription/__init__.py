"""Direct transcription of planning problems: grids, finite differences, NLP assembly."""
