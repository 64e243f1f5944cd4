"""Protocol emulators of the cell's devices on loopback, for tests and benchmarks."""
