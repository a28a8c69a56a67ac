"""Gymnasium environments of the course, registered on import."""
