"""Deployment targets: turn a network (and a trained run) into hardware artifacts."""
