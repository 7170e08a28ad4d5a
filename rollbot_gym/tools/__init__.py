"""Tools around the envs: episode videos, the live viewer, and the writer of generated Markdown tables."""
