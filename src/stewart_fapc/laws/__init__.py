"""Pure-numpy control laws (no Drake import): what a real-time target would run."""
