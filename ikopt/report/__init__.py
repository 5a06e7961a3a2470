"""Reports: result folders and figures."""
