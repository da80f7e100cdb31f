"""Gymnasium environments of seamless-sim, registered on import."""
