"""Emission: C and manifest from the derived functions (``generated/<model>/``), replaced as a
whole, and loading the built libraries back into Python."""
