"""The virtual cell's renderer: ray casting, shading, projector and sensor models that turn
a pose into raw camera frames."""
