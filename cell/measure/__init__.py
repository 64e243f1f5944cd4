"""One measurement and what is made of it: acquisition, exposures, the lights in the head frame,
per-point colour, and raw captures written and checked."""
