//! Navigation, guidance and control core. See issue 4, items 2-5.
