"""headdriver.decoding."""
