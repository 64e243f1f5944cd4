"""Drivers of the real cell behind the device interfaces, configured by a hardware file."""
