"""Driver tests: the firmware drivers against the emulated chips."""
