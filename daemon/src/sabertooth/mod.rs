//! Sabertooth 2x32 protocols: codec, link, driver emulation. See issue 3.
