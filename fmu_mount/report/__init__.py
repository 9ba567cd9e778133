"""Reports: figures and tables written from runs (no number is hard-coded)."""
