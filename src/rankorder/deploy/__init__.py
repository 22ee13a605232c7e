"""Deployment targets: turn a (trained) network into artifacts (``rankorder export --target``)."""
