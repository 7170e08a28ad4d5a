"""Tools around the envs: episode videos, the live viewer, and the README table writer."""
