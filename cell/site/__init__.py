"""Site files: the room's walls, ceilings and sections, platform positions, lift heights and head
settings, read from TOML and checked field by field."""
