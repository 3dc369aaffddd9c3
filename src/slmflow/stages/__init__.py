"""Pipeline stages: the only code that reads and writes checkpoints."""
