//! The clock moved to [`crate::time`] (below every layer that needs it); these names stay for
//! callers outside the daemon crate.

pub use crate::time::{monotonic_ns, sleep_until_ns};
