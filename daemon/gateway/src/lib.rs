//! scomber-gateway: the vehicle bus's state and events, published on Zenoh for shore.
//!
//! On the vehicle the gateway is one more monitor of `<prefix>/state` and `<prefix>/events`
//! (two subscriber slots; it can never slow the daemon: the bus's publishers never wait for
//! subscribers). It publishes on Zenoh under `scomber/<vehicle-id>/state` (at a configured rate,
//! the newest state each period) and `scomber/<vehicle-id>/events` (every event), each message
//! the JSON object a recording holds ([`scomber_daemon::ctl::schema`]: unknown values omitted,
//! validated by the recording's JSON Schema). The network is Zenoh's: a lost shore link costs
//! the vehicle nothing, and Zenoh reconnects on its own. Commands from shore (a queryable on
//! `scomber/<vehicle-id>/command`) are off unless an allow-list of command kinds is given and
//! Zenoh's links are TLS only; Zenoh's own mutual TLS and access control decide who may query.
//!
//! [`keys`] names the key expressions, [`forward`] decides what goes out when (plain state,
//! stepped with the bus's samples and the monotonic time), [`command`] is the command JSON, the
//! allow-list and the replies, [`fleet`] is the shore's view of the vehicles heard, [`session`]
//! the Zenoh options and the TLS check. The binaries are thin shells around them:
//! `scomber-gateway` on the vehicle (bus, Zenoh session, signals), `scomber-shore` on shore
//! (`status`, `monitor`, `fleet`, `record` and the commands over Zenoh). The shore tool is a binary of this crate, not a
//! feature of scomberctl: a feature would be unified into scomber-daemon whenever the workspace
//! builds, linking Zenoh into scomberd.

pub mod command;
pub mod fleet;
pub mod forward;
pub mod keys;
pub mod session;
