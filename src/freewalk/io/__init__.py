"""Readers and writers: atomic output files, motion exports (BVH, glTF, CSV, NPZ)."""
