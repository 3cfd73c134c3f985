//! Vehicle bus contract (iceoryx2 0.10). See issue 4, item 1.
