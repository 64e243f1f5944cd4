"""Decoding a raw capture into a scan: phase and Gray code, HDR choice, phase filter,
triangulation (camera-projector and stereo) and point lists."""
