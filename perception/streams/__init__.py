"""Skeleton and face streams: recorded sources (files, video) and seeded synthetic sources."""
